// SPDX-License-Identifier: MIT
// read_motion and the evaluation of a Motion (emit/reader.hpp): the
// keyframe curve of pipeline::evaluate for .mrs and .json, glTF's
// interpolations (LINEAR lerp/slerp, STEP, CUBICSPLINE Hermite) for the
// tracks of .gltf, .glb and .bvh.
#include "emit/reader.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <system_error>

#include "common/number_format.hpp"
#include "emit/mrscript.hpp"
#include "emit/reader_detail.hpp"
#include "pipeline/bezier.hpp"

namespace wandrec::emit {

namespace {

using Interp = SampledTrack::Interpolation;

// Index k of the segment [times[k], times[k+1]) holding t (times.size() >= 2,
// times.front() < t < times.back()).
std::size_t segment_of(const std::vector<double>& times, double t) {
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  return static_cast<std::size_t>(it - times.begin()) - 1;
}

template <typename V>
const V& value_at(const SampledTrack& tr, const std::vector<V>& vals, std::size_t k) {
  return vals[tr.interpolation == Interp::CubicSpline ? 3 * k + 1 : k];
}

// glTF 2.0 CUBICSPLINE (Appendix C): value v, out-tangent b of k, value and
// in-tangent a of k + 1, td the segment's duration, s in [0, 1].
template <typename V>
V hermite(const V& v0, const V& b0, const V& v1, const V& a1, double td, double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * v0 + td * (s3 - 2 * s2 + s) * b0 + (-2 * s3 + 3 * s2) * v1 +
         td * (s3 - s2) * a1;
}

Eigen::Vector3d sample_vector(const SampledTrack& tr, double t) {
  const auto& v = tr.vectors;
  const std::size_t n = tr.times.size();
  if (n == 1 || t <= tr.times.front()) return value_at(tr, v, 0);
  if (t >= tr.times.back()) return value_at(tr, v, n - 1);
  const std::size_t k = segment_of(tr.times, t);
  const double t0 = tr.times[k], td = tr.times[k + 1] - t0, s = (t - t0) / td;
  switch (tr.interpolation) {
    case Interp::Step: return v[k];
    case Interp::Linear: return v[k] + s * (v[k + 1] - v[k]);
    case Interp::CubicSpline:
      return hermite(v[3 * k + 1], v[3 * k + 2], v[3 * k + 4], v[3 * k + 3], td, s);
  }
  return v[k];
}

Eigen::Quaterniond sample_quat(const SampledTrack& tr, double t) {
  const auto& q = tr.quats;
  const std::size_t n = tr.times.size();
  if (n == 1 || t <= tr.times.front()) return value_at(tr, q, 0).normalized();
  if (t >= tr.times.back()) return value_at(tr, q, n - 1).normalized();
  const std::size_t k = segment_of(tr.times, t);
  const double t0 = tr.times[k], td = tr.times[k + 1] - t0, s = (t - t0) / td;
  switch (tr.interpolation) {
    case Interp::Step: return q[k].normalized();
    case Interp::Linear: return q[k].normalized().slerp(s, q[k + 1].normalized());
    case Interp::CubicSpline: {
      const Eigen::Vector4d c =
          hermite<Eigen::Vector4d>(q[3 * k + 1].coeffs(), q[3 * k + 2].coeffs(),
                                   q[3 * k + 4].coeffs(), q[3 * k + 3].coeffs(), td, s);
      // Opposite tangents can cancel: then the nearer value.
      if (!(c.norm() > 1e-9)) return (s < 0.5 ? q[3 * k + 1] : q[3 * k + 4]).normalized();
      return Eigen::Quaterniond(c).normalized();
    }
  }
  return q[k];
}

Eigen::Quaterniond canonical(Eigen::Quaterniond q) {
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

// The map of a +Y up file's metres to the recording frame's mm.
Eigen::Matrix3d recording_from_yup(Frame frame) {
  return 1e3 * yup_from_input(frame).transpose();
}

// Extends the box by the cubic c0 + c1 s + c2 s^2 + c3 s^3 over s in [0, 1]:
// its ends and the roots of its derivative, per coordinate.
void extend_cubic(Eigen::AlignedBox3d& box, const Eigen::Vector3d& c0, const Eigen::Vector3d& c1,
                  const Eigen::Vector3d& c2, const Eigen::Vector3d& c3) {
  auto at = [&](double s) { return Eigen::Vector3d(c0 + s * (c1 + s * (c2 + s * c3))); };
  box.extend(at(0.0));
  box.extend(at(1.0));
  for (int i = 0; i < 3; ++i) {
    // 3 c3 s^2 + 2 c2 s + c1 = 0
    const double a = 3 * c3[i], b = 2 * c2[i], c = c1[i];
    double roots[2];
    int nr = 0;
    const double scale = std::abs(a) + std::abs(b) + std::abs(c);
    if (scale == 0.0) continue;
    if (std::abs(a) <= 1e-14 * scale) {
      if (b != 0.0) roots[nr++] = -c / b;
    } else {
      const double disc = b * b - 4 * a * c;
      if (disc >= 0.0) {
        const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
        roots[nr++] = q / a;
        if (q != 0.0) roots[nr++] = c / q;
      }
    }
    for (int r = 0; r < nr; ++r) {
      if (roots[r] > 0.0 && roots[r] < 1.0) {
        const Eigen::Vector3d p = at(roots[r]);
        box.min()[i] = std::min(box.min()[i], p[i]);
        box.max()[i] = std::max(box.max()[i], p[i]);
      }
    }
  }
}

}  // namespace

const char* to_string(MotionFormat f) {
  switch (f) {
    case MotionFormat::Mrs: return "mrs";
    case MotionFormat::Json: return "json";
    case MotionFormat::Gltf: return "gltf";
    case MotionFormat::Glb: return "glb";
    case MotionFormat::Bvh: return "bvh";
  }
  return "?";
}

std::optional<MotionFormat> motion_format_of(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  for (MotionFormat f : {MotionFormat::Mrs, MotionFormat::Json, MotionFormat::Gltf,
                         MotionFormat::Glb, MotionFormat::Bvh}) {
    if (ext == std::string(".") + to_string(f)) return f;
  }
  return std::nullopt;
}

Motion read_motion(std::string_view bytes, MotionFormat format, const std::string& file) {
  if (bytes.size() > kMaxMotionFileBytes)
    throw InputError(file, "larger than " + std::to_string(kMaxMotionFileBytes >> 20) + " MiB");
  switch (format) {
    case MotionFormat::Json: return detail::read_json_motion(bytes, file);
    case MotionFormat::Gltf: return detail::read_gltf(bytes, file, false);
    case MotionFormat::Glb: return detail::read_gltf(bytes, file, true);
    case MotionFormat::Bvh: return detail::read_bvh(bytes, file);
    case MotionFormat::Mrs: break;
  }
  const MrsScript s = parse_mrs(bytes, file);
  auto too_big = [](const Eigen::Vector3d& v) { return v.cwiseAbs().maxCoeff() > kMaxMotionValue; };
  if (too_big(s.origin)) throw InputError(file, "origin is beyond +-1e12");
  for (std::size_t i = 0; i < s.keyframes.size(); ++i) {
    const auto& k = s.keyframes[i];
    if (std::abs(k.s.t) > kMaxMotionValue || too_big(k.s.p) || too_big(k.s.v) ||
        (k.v_in && too_big(*k.v_in)))
      throw InputError(file, "keyframe " + std::to_string(i) + " holds a number beyond +-1e12");
  }
  Motion m;
  m.file = file;
  m.format = MotionFormat::Mrs;
  m.name = s.method;
  m.axes = "the recording frame (camera or world; not stated in the file)";
  m.units = "mm, s";
  m.interpolation = "position bezier3, orientation slerp, outside hold";
  m.keyframes = s.keyframes;
  m.origin = s.origin;
  m.relative = s.relative;
  m.count = s.keyframes.size();
  m.t_first = s.keyframes.front().s.t;
  m.t_last = s.keyframes.back().s.t;
  return m;
}

Motion read_motion_file(const std::filesystem::path& path) {
  const std::string file = path.string();
  const auto format = motion_format_of(path);
  if (!format)
    throw InputError(file, "unknown extension '" + path.extension().string() +
                               "' (inspect reads .mrs, .json, .gltf, .glb, .bvh)");
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw InputError(file, "cannot open: no such file");
  if (!std::filesystem::is_regular_file(status)) throw InputError(file, "not a regular file");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(file, "cannot read: " + ec.message());
  if (size > kMaxMotionFileBytes)
    throw InputError(file, "larger than " + std::to_string(kMaxMotionFileBytes >> 20) + " MiB");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(file, "cannot open");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size)) throw InputError(file, "read error");
  return read_motion(bytes, *format, file);
}

Frame recording_frame(const Motion& m, Frame assumed) {
  return m.frame.value_or(assumed);
}

MotionPose pose_at(const Motion& m, double t, Frame frame) {
  if (!std::isfinite(t))
    throw std::invalid_argument("pose_at: time is not finite: " + describe_double(t));
  if (!m.yup) {
    const auto c = pipeline::evaluate(m.keyframes, t);
    return {(m.relative ? m.origin : Eigen::Vector3d::Zero()) + c.p, canonical(c.q)};
  }
  const double local = t - m.time_offset;
  const Eigen::Vector3d p =
      m.translation ? sample_vector(*m.translation, local) : m.fixed_translation;
  const Eigen::Quaterniond q = m.rotation ? sample_quat(*m.rotation, local) : m.fixed_rotation;
  const Eigen::Vector3d world = m.parent_rotation * p + m.parent_translation;
  const Eigen::Quaterniond wq = m.parent_rotation * q;
  const Eigen::Matrix3d C = yup_from_input(frame);
  return {recording_from_yup(frame) * world, canonical(Eigen::Quaterniond(C.transpose()) * wq)};
}

Eigen::AlignedBox3d position_bounds(const Motion& m, Frame frame) {
  Eigen::AlignedBox3d box;
  if (!m.yup) {
    const Eigen::Vector3d base = m.relative ? m.origin : Eigen::Vector3d::Zero();
    const auto& K = m.keyframes;
    box.extend(base + K.front().s.p);
    for (std::size_t k = 0; k + 1 < K.size(); ++k) {
      const double T = K[k + 1].s.t - K[k].s.t;
      const Eigen::Vector3d P0 = base + K[k].s.p, P3 = base + K[k + 1].s.p;
      const Eigen::Vector3d P1 = P0 + K[k].s.v * (T / 3.0);
      const Eigen::Vector3d P2 = P3 - pipeline::incoming_velocity(K[k + 1]) * (T / 3.0);
      extend_cubic(box, P0, 3 * (P1 - P0), 3 * (P2 - 2 * P1 + P0), P3 - 3 * P2 + 3 * P1 - P0);
    }
    return box;
  }
  const Eigen::Matrix3d A = recording_from_yup(frame) * m.parent_rotation.toRotationMatrix();
  const Eigen::Vector3d b = recording_from_yup(frame) * m.parent_translation;
  if (!m.translation) {
    box.extend(A * m.fixed_translation + b);
    return box;
  }
  const SampledTrack& tr = *m.translation;
  const auto& v = tr.vectors;
  const std::size_t n = tr.times.size();
  if (tr.interpolation != Interp::CubicSpline || n == 1) {
    for (std::size_t k = 0; k < n; ++k) box.extend(A * value_at(tr, v, k) + b);
    return box;
  }
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double td = tr.times[k + 1] - tr.times[k];
    const Eigen::Vector3d v0 = v[3 * k + 1], b0 = v[3 * k + 2], v1 = v[3 * k + 4],
                          a1 = v[3 * k + 3];
    const Eigen::Vector3d c3 = 2 * v0 + td * b0 - 2 * v1 + td * a1;
    const Eigen::Vector3d c2 = -3 * v0 - 2 * td * b0 + 3 * v1 - td * a1;
    const Eigen::Vector3d c1 = td * b0;
    extend_cubic(box, A * v0 + b, A * c1, A * c2, A * c3);
  }
  return box;
}

}  // namespace wandrec::emit
