// A 1 kHz control loop: each tick, IK of a joint trajectory (a pitch and roll sweep) to servo commands,
// FK back from the servo angles (warm start: the last tick), and the joint torques mapped to servo torques.
// Prints the worst FK error, the worst tick and the ticks that missed their 1 ms; exits 1 if a tick fails.
//   loop_1khz [--seconds S] [design.toml]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "linkage.hpp"

int main(int argc, char** argv) {
  double seconds = 1.0;
  std::string path = std::string(LINKAGE_DESIGNS) + "/humanoid-example.toml";
  for (int i = 1; i < argc; i++) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else {
      path = argv[i];
    }
  }
  auto linkage = linkage_rs::Linkage::from_file(path);
  linkage_rs::Transmission transmission(linkage);
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::microseconds(1000);
  const int ticks = static_cast<int>(seconds * 1000.0);
  double worst_fk = 0.0, worst_tick_us = 0.0;
  int missed = 0;
  auto next = clock::now();
  for (int k = 0; k < ticks; k++) {
    const double t = k * 1e-3, w = 2.0 * M_PI;
    // Pitch -20..+10 deg at 1 Hz, roll +-10 deg at 0.5 Hz; their rates; an ankle moment.
    linkage_rs::State joint{{-0.087 + 0.262 * std::sin(w * t), 0.175 * std::sin(0.5 * w * t)},
                         {0.262 * w * std::cos(w * t), 0.175 * 0.5 * w * std::cos(0.5 * w * t)},
                         {20.0 * std::sin(w * t), 5.0}};
    const auto start = clock::now();
    linkage_rs::State actuator, measured;
    int s = transmission.joint_to_actuator(joint, actuator);  // servo commands
    if (s == LINKAGE_OK) s = transmission.actuator_to_joint(actuator, measured);  // as if read back
    const double tick_us = std::chrono::duration<double, std::micro>(clock::now() - start).count();
    if (s != LINKAGE_OK) {
      std::fprintf(stderr, "tick %d: %s: %s\n", k, linkage_status_name(s), linkage_last_error());
      return 1;
    }
    worst_fk = std::fmax(worst_fk, std::fmax(std::fabs(measured.position[0] - joint.position[0]),
                                             std::fabs(measured.position[1] - joint.position[1])));
    worst_tick_us = std::fmax(worst_tick_us, tick_us);
    next += period;
    if (clock::now() > next) missed++;
    std::this_thread::sleep_until(next);
  }
  std::printf("%d ticks at 1 kHz: worst FK error %.2e rad, worst tick %.1f us, %d missed\n", ticks, worst_fk,
              worst_tick_us, missed);
  // Fails on a wrong answer, not on a late tick: this is not a real-time system.
  return worst_fk < 1e-10 ? 0 : 1;
}
