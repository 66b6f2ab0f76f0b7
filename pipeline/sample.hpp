// SPDX-License-Identifier: MIT
#pragma once
// One recorded pose sample (method.md, table 1) and a keyframe.
// Units: time s since recording start, position mm, velocity mm/s.
// Orientation is a unit quaternion (Euler angles exist only at file edges).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace wandrec::pipeline {

struct Sample {
  double t = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
};

using Samples = std::vector<Sample>;

// Samples timed in seconds since the first (t = 0), and the first sample's
// own time as exact integer nanoseconds (e.g. an epoch stamp).
struct Recording {
  Samples samples;
  std::int64_t start_ns = 0;
};

// Seconds from `from_ns` to `to_ns`, subtracted in integers: the nearest
// double to the exact difference (the caller keeps it within int64).
inline double seconds_between(std::int64_t from_ns, std::int64_t to_ns) {
  return static_cast<double>(to_ns - from_ns) / 1e9;
}

// Why a sample became a keyframe.
enum class KeyframeReason { First, Last, Inflection, Angle, ErrorBound, Break, Rotation };

// Every reason, in the order files list them.
inline constexpr KeyframeReason kKeyframeReasons[] = {
    KeyframeReason::First,   KeyframeReason::Last,       KeyframeReason::Inflection,
    KeyframeReason::Angle,   KeyframeReason::ErrorBound, KeyframeReason::Break,
    KeyframeReason::Rotation};

const char* to_string(KeyframeReason r);

// A keyframe's velocity is s.v on both sides, unless it has split tangents
// (a velocity break: bounce, corner): then the curve arrives with `v_in` and
// leaves with s.v.
struct Keyframe {
  Sample s;               // position, (outgoing) velocity, orientation at the keyframe
  std::size_t index = 0;  // index into the optimised samples it came from
  KeyframeReason reason = KeyframeReason::First;
  std::optional<Eigen::Vector3d> v_in;  // incoming velocity when it differs from s.v
};

// The velocity with which the curve arrives at k.
inline const Eigen::Vector3d& incoming_velocity(const Keyframe& k) {
  return k.v_in ? *k.v_in : k.s.v;
}

using Keyframes = std::vector<Keyframe>;

}  // namespace wandrec::pipeline
