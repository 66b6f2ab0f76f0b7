// SPDX-License-Identifier: MIT
// render_bvh: the motion as a Biovision Hierarchy file, the motion-capture
// interchange of Blender, Maya and MotionBuilder. One root joint named NAME
// with six channels (position in metres, then Z, X, Y Euler rotations in
// degrees: the joint's rotation is Rz * Rx * Ry), +Y up, right-handed, one
// frame per 1 / bvh_rate_hz from the first keyframe up to the last. A short
// End Site along +Y gives importers a bone to draw. BVH has no metadata
// field, so the axes and units are fixed by docs/emitters.md.
#include <charconv>
#include <cmath>
#include <numbers>
#include <string>

#include "emit/emit.hpp"
#include "pipeline/bezier.hpp"

namespace wandrec::emit {
namespace {

void put_fixed(std::string& out, double v) {
  if (std::abs(v) < 5e-7) v = 0.0;  // no "-0.000000"
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, 6);
  out.append(buf, r.ptr);
}

double wrap_near(double a, double ref) {
  const double two_pi = 2.0 * std::numbers::pi;
  return a - two_pi * std::round((a - ref) / two_pi);
}

// Z, X, Y angles (rad) with R = Rz(a) Rx(b) Ry(c): of the two solutions
// (and their 2 pi shifts) the one nearest to `prev`, so that the channels
// do not jump between frames.
Eigen::Vector3d zxy_angles(const Eigen::Matrix3d& R, const Eigen::Vector3d* prev) {
  const Eigen::Vector3d e = R.eulerAngles(2, 0, 1);
  if (!prev) return e;
  const double pi = std::numbers::pi;
  const Eigen::Vector3d cands[2] = {e, Eigen::Vector3d(e[0] + pi, pi - e[1], e[2] + pi)};
  Eigen::Vector3d best;
  double best_d = INFINITY;
  for (const auto& c : cands) {
    Eigen::Vector3d w;
    for (int i = 0; i < 3; ++i) w[i] = wrap_near(c[i], (*prev)[i]);
    const double d = (w - *prev).cwiseAbs().sum();
    if (d < best_d) {
      best_d = d;
      best = w;
    }
  }
  return best;
}

}  // namespace

std::string render_bvh(const EmitInput& in) {
  const auto& K = in.keyframes;
  const Eigen::Matrix3d C = yup_from_input(in.frame);
  const double t_first = K.front().s.t, t_last = K.back().s.t;
  const double rate = in.bvh_rate_hz;
  const auto frames = static_cast<std::size_t>(std::floor((t_last - t_first) * rate + 1e-9)) + 1;
  const Eigen::Vector3d base = in.relative ? in.origin : Eigen::Vector3d::Zero();
  std::string out;
  out += "HIERARCHY\nROOT " + in.name + "\n{\n";
  out += "\tOFFSET 0.000000 0.000000 0.000000\n";
  out += "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
  out += "\tEnd Site\n\t{\n\t\tOFFSET 0.000000 ";
  put_fixed(out, 0.5 * in.mesh.edge_mm * 1e-3);
  out += " 0.000000\n\t}\n}\nMOTION\n";
  out += "Frames: " + std::to_string(frames) + "\nFrame Time: ";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, 1.0 / rate);
  out.append(buf, r.ptr);
  out += "\n";
  Eigen::Vector3d prev;
  for (std::size_t i = 0; i < frames; ++i) {
    const double t = std::min(t_last, t_first + static_cast<double>(i) / rate);
    const auto s = pipeline::evaluate(K, t);
    const Eigen::Vector3d p = C * (base + s.p) * 1e-3;
    const Eigen::Vector3d e =
        zxy_angles(C * s.q.normalized().toRotationMatrix(), i ? &prev : nullptr);
    prev = e;
    for (int c = 0; c < 3; ++c) {
      put_fixed(out, p[c]);
      out += ' ';
    }
    for (int c = 0; c < 3; ++c) {
      put_fixed(out, e[c] * 180.0 / std::numbers::pi);
      out += c < 2 ? ' ' : '\n';
    }
  }
  return out;
}

}  // namespace wandrec::emit
