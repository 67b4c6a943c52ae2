// The C++ wrapper: the reference values of tests/reference.txt (also checked by the Rust and C tests),
// the transmission both ways, errors as statuses and exceptions, no allocation in the per-pose calls.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "linkage.hpp"

extern "C" volatile long linkage_test_allocations;
extern "C" volatile int linkage_test_counting;

static int failures = 0;
#define CHECK(cond, what)                                                                  \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      std::fprintf(stderr, "%s:%d: %s: %s\n", __FILE__, __LINE__, #cond, std::string(what).c_str()); \
      failures++;                                                                          \
    }                                                                                      \
  } while (0)

static std::string design(const std::string& name) { return std::string(LINKAGE_DESIGNS) + "/" + name; }

static bool near(const linkage_rs::Pair& a, const linkage_rs::Pair& b, double tol) {
  return std::fabs(a[0] - b[0]) < tol && std::fabs(a[1] - b[1]) < tol;
}

int main() {
  std::ifstream file(LINKAGE_REFERENCE);
  std::string line;
  int rows = 0;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string name;
    linkage_rs::Pair q, servo_ref;
    linkage_rs::Matrix j_ref;
    in >> name >> q[0] >> q[1] >> servo_ref[0] >> servo_ref[1] >> j_ref[0] >> j_ref[1] >> j_ref[2] >> j_ref[3];
    rows++;
    auto l = linkage_rs::Linkage::from_file(design(name));
    auto servo = l.ik(q);
    CHECK(servo.ok() && near(servo.value, servo_ref, 1e-13), name + ": ik");
    auto j = l.jacobian(q);
    CHECK(j.ok(), name + ": jacobian");
    for (int k = 0; k < 4; k++) CHECK(std::fabs(j.value[k] - j_ref[k]) < 1e-13, name + ": J");
    auto back = l.fk(servo.value, {q[0] - 0.02, q[1] + 0.02});
    CHECK(back.ok() && near(back.value, q, 1e-12), name + ": fk");
    auto modes = l.fk_exact(servo.value);
    bool found = false;
    for (const auto& m : modes.value) found = found || near(m, q, 1e-9);
    CHECK(modes.ok() && found, name + ": fk_exact");

    // The transmission: joint -> actuator -> joint is the identity; power is kept.
    linkage_rs::Transmission tr(l, {0.0, 0.0});
    linkage_rs::State joint{q, {0.4, -0.9}, {3.0, 1.5}}, actuator, again;
    CHECK(tr.joint_to_actuator(joint, actuator) == LINKAGE_OK, name + ": joint_to_actuator");
    CHECK(near(actuator.position, servo_ref, 1e-13), name + ": actuator position");
    CHECK(tr.actuator_to_joint(actuator, again) == LINKAGE_OK, name + ": actuator_to_joint");
    CHECK(near(again.position, q, 1e-12) && near(again.velocity, joint.velocity, 1e-12) &&
              near(again.effort, joint.effort, 1e-12),
          name + ": round trip");
    double p_a = actuator.velocity[0] * actuator.effort[0] + actuator.velocity[1] * actuator.effort[1];
    double p_j = joint.velocity[0] * joint.effort[0] + joint.velocity[1] * joint.effort[1];
    CHECK(std::fabs(p_a - p_j) < 1e-12, name + ": power");
    CHECK(near(tr.last_joint_position(), q, 1e-12), name + ": warm start kept");
  }
  CHECK(rows == 5, "reference rows");

  // Errors: a bad file throws linkage_rs::Error; per-pose failures are statuses.
  bool threw = false;
  try {
    linkage_rs::Linkage::from_file("/nonexistent/design.toml");
  } catch (const linkage_rs::Error& e) {
    threw = e.status() == LINKAGE_ERR_BAD_ARGUMENT && std::strstr(e.what(), "/nonexistent/design.toml");
  }
  CHECK(threw, "bad file throws linkage_rs::Error");
  auto l = linkage_rs::Linkage::from_file(design("paper-2.toml"));
  auto far = l.ik({1.2, 1.2});
  CHECK(far.status == LINKAGE_ERR_UNREACHABLE && std::isnan(far.value[0]), far.message());
  auto nan = l.ik({std::nan(""), 0.0});
  CHECK(nan.status == LINKAGE_ERR_BAD_ARGUMENT, nan.message());
  auto wide = l.ik({0.0, 0.6});
  CHECK(wide.status == LINKAGE_ERR_BEYOND_LIMIT && std::isfinite(wide.value[0]), wide.message());
  threw = false;
  try {
    far.value_or_throw();
  } catch (const linkage_rs::Error& e) {
    threw = e.status() == LINKAGE_ERR_UNREACHABLE;
  }
  CHECK(threw, "value_or_throw");

  // The transmission's per-call work allocates nothing.
  auto h = linkage_rs::Linkage::from_file(design("humanoid-example.toml"));
  linkage_rs::Transmission tr(h);
  linkage_rs::State joint{{-0.3, 0.1}, {0.5, 0.5}, {1.0, -1.0}}, actuator, back;
  int s = tr.joint_to_actuator(joint, actuator) | tr.actuator_to_joint(actuator, back);
  linkage_test_allocations = 0;
  linkage_test_counting = 1;
  for (int i = 0; i < 1000; i++) {
    joint.position[0] = -0.3 + 1e-4 * i;
    s |= tr.joint_to_actuator(joint, actuator);
    s |= tr.actuator_to_joint(actuator, back);
    s |= h.ik({1.5, 1.5}).status != LINKAGE_ERR_UNREACHABLE;
  }
  linkage_test_counting = 0;
  CHECK(s == 0, linkage_last_error());
  CHECK(linkage_test_allocations == 0, std::to_string(linkage_test_allocations) + " allocations");

  if (failures) {
    std::fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  std::printf("C++ wrapper: all checks passed\n");
  return 0;
}
