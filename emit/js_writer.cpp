// SPDX-License-Identifier: MIT
// render_js / render_cjs: the motion method as a self-contained JavaScript
// module, twice: NAME.js an ES module (default and named exports), NAME.cjs
// CommonJS (`module.exports`, or a global `wandrecMotions[name]` when loaded
// as a classic script). Both hold the same body.
#include "emit/emit.hpp"
#include "emit/text.hpp"

namespace wandrec::emit {

namespace {

// The interpolation part, the same arithmetic as pipeline/bezier.cpp and
// Eigen's slerp.
constexpr const char* kJsInterpolation = R"JS(
  // interpolation part -----------------------------------------------------
  // Between keyframes k0 and k1 (T = t1 - t0, u = (t - t0) / T) the position
  // is the cubic Bezier with P1 = P0 + V0*T/3 and P2 = P3 - V3*T/3, V0 the
  // velocity leaving k0 and V3 the one arriving at k1 (its entries 11..13
  // when it has split tangents, else 4..6); the orientation is slerp along
  // the shorter arc. Outside the table the end keyframe is held.
  const EPS_ONE = 1.0 - 2.220446049250313e-16;

  function slerp(a, b, u) {
    const d = a[7] * b[7] + a[8] * b[8] + a[9] * b[9] + a[10] * b[10];
    const ad = Math.abs(d);
    let s0, s1;
    if (ad >= EPS_ONE) {
      s0 = 1.0 - u;
      s1 = u;
    } else {
      const theta = Math.acos(ad);
      const st = Math.sin(theta);
      s0 = Math.sin((1.0 - u) * theta) / st;
      s1 = Math.sin(u * theta) / st;
    }
    if (d < 0.0) s1 = -s1;
    let w = s0 * a[7] + s1 * b[7];
    let x = s0 * a[8] + s1 * b[8];
    let y = s0 * a[9] + s1 * b[9];
    let z = s0 * a[10] + s1 * b[10];
    const n = Math.sqrt(w * w + x * x + y * y + z * z);
    if (n > 0.0) {
      w /= n;
      x /= n;
      y /= n;
      z /= n;
    }
    return { w, x, y, z };
  }

  function hold(k) {
    return { p: [k[1], k[2], k[3]], v: [k[4], k[5], k[6]], q: { w: k[7], x: k[8], y: k[9], z: k[10] } };
  }

  function segment(k0, k1, t) {
    const T = k1[0] - k0[0];
    const u = Math.min(Math.max((t - k0[0]) / T, 0.0), 1.0);
    const a = 1.0 - u;
    const b0 = a * a * a, b1 = 3.0 * a * a * u, b2 = 3.0 * a * u * u, b3 = u * u * u;
    const p = [0, 0, 0], v = [0, 0, 0];
    const vin = k1.length > 11 ? 11 : 4;
    for (let i = 0; i < 3; i++) {
      const p0 = k0[1 + i];
      const p1 = k0[1 + i] + k0[4 + i] * (T / 3.0);
      const p2 = k1[1 + i] - k1[vin + i] * (T / 3.0);
      const p3 = k1[1 + i];
      p[i] = b0 * p0 + b1 * p1 + b2 * p2 + b3 * p3;
      v[i] = (3.0 * a * a * (p1 - p0) + 6.0 * a * u * (p2 - p1) + 3.0 * u * u * (p3 - p2)) / T;
    }
    return { p, v, q: slerp(k0, k1, u) };
  }

  // The keyframe information part is advanced as time passes: `cursor` is
  // the current pair (cursor, cursor + 1); a jump back in time searches again.
  let cursor = 0;

  // Pose at method time t (s): { p: [x, y, z] mm, v: [x, y, z] mm/s,
  // q: {w, x, y, z} }, positions in the keyframe frame (see M.relative).
  // A time that is not a finite number throws a RangeError.
  M.evaluate = function (t) {
    if (typeof t !== "number" || !Number.isFinite(t)) {
      throw new RangeError("evaluate: time is not a finite number: " + String(t));
    }
    const K = M.keyframes;
    const n = K.length;
    if (n === 1 || t <= K[0][0]) return hold(K[0]);
    if (t >= K[n - 1][0]) return hold(K[n - 1]);
    if (t < K[cursor][0]) {
      let lo = 0, hi = n - 1;
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (K[mid][0] <= t) lo = mid; else hi = mid;
      }
      cursor = lo;
    }
    while (cursor < n - 2 && K[cursor + 1][0] <= t) cursor++;
    return segment(K[cursor], K[cursor + 1], t);
  };

  // Method time for the caller's clock time `now` (s) under M.call.
  M.methodTime = function (now) {
    const K = M.keyframes;
    const t0 = K[0][0], t1 = K[K.length - 1][0];
    let d = (now - M.call.start) * M.call.scale;
    const span = t1 - t0;
    if (M.call.loop && span > 0.0) {
      d = d % span;
      if (d < 0.0) d += span;
    }
    return t0 + d;
  };

  // What a server playing the method shows at clock time `now`.
  M.play = function (now) {
    return M.evaluate(M.methodTime(now));
  };

  // World position of a pose: origin (or `anchor`) + p when relative.
  M.world = function (pose, anchor) {
    if (!M.relative) return pose.p.slice();
    const o = anchor || M.origin;
    return [o[0] + pose.p[0], o[1] + pose.p[1], o[2] + pose.p[2]];
  };

  return M;
)JS";

// The factory's body: data and interpolation part, ending in `return M;`.
std::string js_body(const EmitInput& in) {
  using detail::num;
  std::string o;
  o += "  \"use strict\";\n";
  o += "  const M = {};\n";
  o += "  M.name = " + detail::quoted(in.name) + ";\n";
  o += "  M.units = { length: \"mm\", time: \"s\" };\n";
  const auto axes = axis_directions(in.frame);
  o += std::string("  M.axes = { frame: \"") + to_string(in.frame) + "\", x: \"" + axes[0] +
       "\", y: \"" + axes[1] + "\", z: \"" + axes[2] + "\", handedness: \"right\" };\n";
  o += "  M.source = " + detail::quoted(in.source) + ";\n";
  o += "  M.origin = [" + detail::join3(in.origin) + "];\n";
  o += std::string("  M.relative = ") + (in.relative ? "true" : "false") + ";\n";
  o += "  M.call = { start: " + num(in.playback.start) + ", scale: " + num(in.playback.time_scale) +
       ", loop: " + (in.playback.loop ? "true" : "false") + " };\n";
  o += "\n  // keyframe information part -------------------------------------------\n";
  o += "  // [t, px, py, pz, vx, vy, vz, qw, qx, qy, qz (, in vx, vy, vz)]\n";
  o += "  M.keyframes = [\n";
  for (const auto& k : in.keyframes) {
    const auto& s = k.s;
    o += "    [" + num(s.t) + ", " + detail::join3(s.p) + ", " + detail::join3(s.v) + ", " +
         num(s.q.w()) + ", " + num(s.q.x()) + ", " + num(s.q.y()) + ", " + num(s.q.z());
    if (k.v_in) o += ", " + detail::join3(*k.v_in);
    o += "],\n";
  }
  o += "  ];\n";
  o += kJsInterpolation;
  return o;
}

}  // namespace

std::string render_js(const EmitInput& in) {
  std::string o;
  o += "// " + in.name + ".js: wandrec motion method (docs/emitters.md), an ES module.\n";
  o += "// import m from \"./" + in.name + ".js\"; const pose = m.play(now);\n";
  o += "// CommonJS: require(\"./" + in.name + ".cjs\"). Units: mm, mm/s, s;\n";
  o += "// orientation unit quaternions {w, x, y, z}.\n";
  o += "const M = (function () {\n";
  o += js_body(in);
  o += "})();\n";
  o += "export default M;\n";
  o += "export const { name, units, axes, source, origin, relative, call, keyframes, evaluate, "
       "methodTime, play, world } = M;\n";
  return o;
}

std::string render_cjs(const EmitInput& in) {
  std::string o;
  o += "// " + in.name + ".cjs: wandrec motion method (docs/emitters.md), CommonJS.\n";
  o += "// const m = require(\"./" + in.name + ".cjs\"); const pose = m.play(now);\n";
  o += "// As a classic script: globalThis.wandrecMotions[\"" + in.name +
       "\"]. ES module: " + in.name + ".js.\n";
  o += "// Units: mm, mm/s, s; orientation unit quaternions {w, x, y, z}.\n";
  o += "(function (root, factory) {\n";
  o += "  if (typeof module === \"object\" && module.exports) {\n";
  o += "    module.exports = factory();\n";
  o += "  } else {\n";
  o += "    root.wandrecMotions = root.wandrecMotions || {};\n";
  o += "    root.wandrecMotions[" + detail::quoted(in.name) + "] = factory();\n";
  o += "  }\n";
  o += "})(typeof globalThis !== \"undefined\" ? globalThis : this, function () {\n";
  o += js_body(in);
  o += "});\n";
  return o;
}

}  // namespace wandrec::emit
