// SPDX-License-Identifier: MIT
#pragma once
// Readers of the emitted motion files (.mrs, .json, .gltf, .glb, .bvh) for
// `wandrec inspect` (docs/emitters.md, "Reading the files back"). Each
// reader validates the whole file and gives a Motion: what the file plays,
// with its stated axes and units, evaluable at any time. Every error is an
// InputError naming the place: "file:line:column: what" for the text
// formats (.mrs, .json, .gltf, .bvh), "file: byte N: what" for .glb. The
// readers treat their input as hostile: sizes are bounded, every index and
// byte range is checked, non-finite numbers are refused. Stateless and
// thread-safe.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/input_error.hpp"
#include "emit/emit.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::emit {

enum class MotionFormat { Mrs, Json, Gltf, Glb, Bvh };

const char* to_string(MotionFormat f);

// The format of a file name by its extension (.mrs, .json, .gltf, .glb,
// .bvh; lower case); nullopt for any other.
std::optional<MotionFormat> motion_format_of(const std::filesystem::path& file);

// Largest file a reader accepts (bytes), the most keyframes or samples
// of a track ...
constexpr std::size_t kMaxMotionFileBytes = std::size_t{256} << 20;
// ... and the largest magnitude of any number (time, coordinate,
// component): beyond it a reader refuses the file.
constexpr std::size_t kMaxMotionSamples = 4000000;
constexpr double kMaxMotionValue = 1e12;

// One sampled track of a glTF animation channel or of BVH frames, in the
// file's own units. CubicSpline holds in-tangent, value, out-tangent per
// time (glTF's layout); Linear and Step one value per time.
struct SampledTrack {
  enum class Interpolation { Linear, Step, CubicSpline };
  Interpolation interpolation = Interpolation::Linear;
  std::vector<double> times;              // s, strictly increasing, finite
  std::vector<Eigen::Vector3d> vectors;   // translation track
  std::vector<Eigen::Quaterniond> quats;  // rotation track (unit)
};

// What a file plays. Keyframe formats (.mrs, .json) hold the Bezier
// keyframes of pipeline::evaluate in the recording frame (mm); the +Y up
// formats (.gltf, .glb, .bvh) hold their animated node in metres.
struct Motion {
  std::string file;  // name used in messages
  MotionFormat format = MotionFormat::Mrs;
  std::string name;
  std::optional<Frame> frame;  // recording frame the file states (glTF extras)
  std::string axes;            // the file's axes, as stated or as its format fixes them
  std::string units;
  std::string interpolation;  // e.g. "position bezier3, orientation slerp"
  bool sampled = false;       // count is of samples (baked glTF, BVH), not keyframes
  std::size_t count = 0;
  double t_first = 0.0, t_last = 0.0;  // span on the method time axis (s)

  // Keyframe formats.
  pipeline::Keyframes keyframes;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  bool relative = true;

  // +Y up formats: method time = track time + time_offset; the node's pose
  // is parent * (translation, rotation), translation and rotation from
  // their tracks or the node's fixed values.
  bool yup = false;
  double time_offset = 0.0;
  std::optional<SampledTrack> translation, rotation;
  Eigen::Vector3d fixed_translation = Eigen::Vector3d::Zero();  // m
  Eigen::Quaterniond fixed_rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d parent_translation = Eigen::Vector3d::Zero();  // m
  Eigen::Quaterniond parent_rotation = Eigen::Quaterniond::Identity();
};

// Reads `bytes` as `format`; `file` names it in messages. Throws
// InputError.
Motion read_motion(std::string_view bytes, MotionFormat format, const std::string& file);

// Reads a regular file of at most kMaxMotionFileBytes, its format by
// motion_format_of. Throws InputError (unknown extension, not a regular
// file, too large, unreadable, or what read_motion finds).
Motion read_motion_file(const std::filesystem::path& path);

// The recording frame to convert a +Y up file back to: the one it states,
// else `assumed`.
Frame recording_frame(const Motion& m, Frame assumed);

struct MotionPose {
  Eigen::Vector3d position_mm;     // where the object is: origin + p (relative) or p
  Eigen::Quaterniond orientation;  // unit, w >= 0
};

// The pose at method time t (finite; outside the span the end poses are
// held) in the recording frame `frame` (used by +Y up files only), mm.
// Throws std::invalid_argument for a non-finite t.
MotionPose pose_at(const Motion& m, double t, Frame frame);

// The exact bounding box of the played positions over the span (mm, the
// recording frame): the extremes of every cubic segment, or of the samples
// of linear and step tracks.
Eigen::AlignedBox3d position_bounds(const Motion& m, Frame frame);

}  // namespace wandrec::emit
