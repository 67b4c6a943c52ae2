// linkage.hpp: C++17 header-only wrapper of linkage.h (docs/c-api.md).
//
// Errors: the constructors throw linkage_rs::Error (loading a design happens outside the control loop); every
// per-pose call is noexcept and returns a linkage_rs::Result<T>, an expected-style value with the C status,
// so that a real-time loop never throws (a throw allocates) and can still use the angles of a pose that is
// beyond a limit (status LINKAGE_ERR_BEYOND_LIMIT, value written). The per-pose calls allocate nothing,
// except fk_exact, which returns a std::vector.
//
// The namespace is linkage_rs: C++ does not allow a namespace named like the C API's struct linkage.
// Units: the design file's firmware convention (radians, rad/s, N m; servo angles with the file's
// servo_zero_deg and servo_sign).
#ifndef LINKAGE_HPP
#define LINKAGE_HPP

#include <array>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "linkage.h"

namespace linkage_rs {

using Pair = std::array<double, 2>;
/// d q / d servo, row-major.
using Matrix = std::array<double, 4>;

/// A failed construction: the C status and this thread's message.
class Error : public std::runtime_error {
 public:
  Error(int status, const std::string& what) : std::runtime_error(what), status_(status) {}
  int status() const noexcept { return status_; }

 private:
  int status_;
};

/// A value with the status of the call that made it. `value` is meaningful when ok(), and also when the
/// status is LINKAGE_ERR_BEYOND_LIMIT (the angles beyond the limit); otherwise it is NaN.
template <class T>
struct Result {
  T value;
  int status;
  bool ok() const noexcept { return status == LINKAGE_OK; }
  explicit operator bool() const noexcept { return ok(); }
  /// This thread's message of the last failed call (valid until the next failure on this thread).
  const char* message() const noexcept { return ok() ? "" : linkage_last_error(); }
  /// The value, or throws linkage_rs::Error (not for real-time code: throwing allocates).
  const T& value_or_throw() const {
    if (!ok()) throw Error(status, linkage_last_error());
    return value;
  }
};

namespace detail {
inline constexpr double nan = std::numeric_limits<double>::quiet_NaN();
inline Pair nan_pair() noexcept { return {nan, nan}; }
}  // namespace detail

/// A linkage from a design file; owns its linkage_t. Movable, not copyable; const methods may be called
/// from several threads at once.
class Linkage {
 public:
  /// Reads a design file (TOML or JSON); throws linkage_rs::Error.
  static Linkage from_file(const std::string& path) { return Linkage(linkage_from_file(path.c_str())); }
  /// A design from the text of a TOML file; throws linkage_rs::Error.
  static Linkage from_toml(const std::string& text) { return Linkage(linkage_from_toml(text.c_str())); }

  /// The C handle, for calls the wrapper does not cover.
  const linkage_t* get() const noexcept { return handle_.get(); }

  /// Servo angles at joint angles q (IK on the linkage's branch).
  Result<Pair> ik(const Pair& q) const noexcept {
    Result<Pair> r{detail::nan_pair(), 0};
    r.status = linkage_ik(get(), q.data(), r.value.data());
    return r;
  }
  /// Joint angles at servo angles, Newton from q_start (the previous solution), branch-checked.
  Result<Pair> fk(const Pair& servo, const Pair& q_start) const noexcept {
    Result<Pair> r{detail::nan_pair(), 0};
    r.status = linkage_fk(get(), servo.data(), q_start.data(), r.value.data());
    return r;
  }
  /// Every real assembly mode at the servo angles (allocates the vector).
  Result<std::vector<Pair>> fk_exact(const Pair& servo) const {
    std::array<double, 2 * LINKAGE_MAX_MODES> q{};
    size_t count = 0;
    int s = linkage_fk_exact(get(), servo.data(), q.data(), LINKAGE_MAX_MODES, &count);
    std::vector<Pair> modes;
    for (size_t i = 0; i < count && s == LINKAGE_OK; ++i) modes.push_back({q[2 * i], q[2 * i + 1]});
    return {modes, s};
  }
  /// J = d q / d servo at q, row-major.
  Result<Matrix> jacobian(const Pair& q) const noexcept {
    Result<Matrix> r{{detail::nan, detail::nan, detail::nan, detail::nan}, 0};
    r.status = linkage_jacobian(get(), q.data(), r.value.data());
    return r;
  }
  /// Servo torques J^T t_joint that hold the joint torques at q.
  Result<Pair> joint_to_servo_torque(const Pair& q, const Pair& t_joint) const noexcept {
    return call(linkage_joint_to_servo_torque, q, t_joint);
  }
  /// Joint torques J^-T t_servo held by the servo torques at q.
  Result<Pair> servo_to_joint_torque(const Pair& q, const Pair& t_servo) const noexcept {
    return call(linkage_servo_to_joint_torque, q, t_servo);
  }
  /// Joint velocities J v_servo at q.
  Result<Pair> servo_to_joint_velocity(const Pair& q, const Pair& v_servo) const noexcept {
    return call(linkage_servo_to_joint_velocity, q, v_servo);
  }
  /// Servo velocities J^-1 v_joint at q.
  Result<Pair> joint_to_servo_velocity(const Pair& q, const Pair& v_joint) const noexcept {
    return call(linkage_joint_to_servo_velocity, q, v_joint);
  }

 private:
  explicit Linkage(linkage_t* l) : handle_(l) {
    if (!l) throw Error(LINKAGE_ERR_BAD_ARGUMENT, linkage_last_error());
  }
  template <class F>
  Result<Pair> call(F f, const Pair& q, const Pair& in) const noexcept {
    Result<Pair> r{detail::nan_pair(), 0};
    r.status = f(get(), q.data(), in.data(), r.value.data());
    return r;
  }
  struct Free {
    void operator()(linkage_t* l) const noexcept { linkage_free(l); }
  };
  std::unique_ptr<linkage_t, Free> handle_;
};

/// Position, velocity and effort of the two actuators (servos) or of the two joints.
struct State {
  Pair position{0.0, 0.0};
  Pair velocity{0.0, 0.0};
  Pair effort{0.0, 0.0};
};

/// The mapping a ros2_control transmission needs, without ROS: actuator <-> joint position, velocity and
/// effort, both ways. Keeps the last joint position as FK's warm start; one object per control loop
/// (not for concurrent use; the Linkage it refers to may be shared). No call allocates or throws.
class Transmission {
 public:
  /// `linkage` must outlive the transmission; `q_start` is the first warm start (the neutral pose).
  explicit Transmission(const Linkage& linkage, const Pair& q_start = {0.0, 0.0}) noexcept
      : linkage_(&linkage), q_last_(q_start) {}

  /// Joint state from actuator state: FK (warm start: the last joint position), q' = J a', t = J^-T t_a.
  /// On failure `joint` is left as it was and the status is returned; beyond a limit it is written.
  int actuator_to_joint(const State& actuator, State& joint) noexcept {
    auto q = linkage_->fk(actuator.position, q_last_);
    if (!q.ok() && q.status != LINKAGE_ERR_BEYOND_LIMIT) return q.status;
    auto v = linkage_->servo_to_joint_velocity(q.value, actuator.velocity);
    if (!v) return v.status;
    auto t = linkage_->servo_to_joint_torque(q.value, actuator.effort);
    if (!t) return t.status;
    q_last_ = q.value;
    joint = State{q.value, v.value, t.value};
    return q.status;
  }

  /// Actuator state from joint state: IK, a' = J^-1 q', t_a = J^T t. Same failure rules.
  int joint_to_actuator(const State& joint, State& actuator) const noexcept {
    auto a = linkage_->ik(joint.position);
    if (!a.ok() && a.status != LINKAGE_ERR_BEYOND_LIMIT) return a.status;
    auto v = linkage_->joint_to_servo_velocity(joint.position, joint.velocity);
    if (!v) return v.status;
    auto t = linkage_->joint_to_servo_torque(joint.position, joint.effort);
    if (!t) return t.status;
    actuator = State{a.value, v.value, t.value};
    return a.status;
  }

  /// The warm start of the next actuator_to_joint.
  const Pair& last_joint_position() const noexcept { return q_last_; }
  void reset(const Pair& q_start) noexcept { q_last_ = q_start; }

 private:
  const Linkage* linkage_;
  Pair q_last_;
};

}  // namespace linkage_rs

#endif  // LINKAGE_HPP
