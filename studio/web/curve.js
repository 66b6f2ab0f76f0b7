// SPDX-License-Identifier: MIT
// The keyframe curve, evaluated in the page exactly as pipeline/bezier.cpp
// does: between keyframes K0 and K1 (T = t1 - t0) the cubic Bezier with
// P1 = P0 + V0 T/3 and P2 = P3 - V3 T/3 at u = (t - t0)/T; orientation by
// slerp along the shorter arc. Outside the keyframes' span: the end pose.
// `k` is the API's keyframe columns {t, x, y, z, vx, vy, vz, vix, viy, viz,
// qw, qx, qy, qz}: V0 is the velocity leaving K0 (vx..), V3 the one arriving
// at K1 (vix..; it differs at a velocity break).

function segmentIndex(t, times) {
  // last i with times[i] <= t (times strictly increasing, t inside the span)
  let lo = 0;
  let hi = times.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}

function slerp(a, b, u) {
  let [bw, bx, by, bz] = b;
  let d = a[0] * bw + a[1] * bx + a[2] * by + a[3] * bz;
  if (d < 0) {
    d = -d;
    bw = -bw; bx = -bx; by = -by; bz = -bz;
  }
  let s0;
  let s1;
  if (1 - d < 1e-12) {
    s0 = 1 - u;
    s1 = u;
  } else {
    const th = Math.acos(Math.min(1, d));
    const sn = Math.sin(th);
    s0 = Math.sin((1 - u) * th) / sn;
    s1 = Math.sin(u * th) / sn;
  }
  const q = [s0 * a[0] + s1 * bw, s0 * a[1] + s1 * bx, s0 * a[2] + s1 * by, s0 * a[3] + s1 * bz];
  const n = Math.hypot(q[0], q[1], q[2], q[3]);
  return q.map((c) => c / n);
}

const pose = (k, i) => ({
  p: [k.x[i], k.y[i], k.z[i]],
  q: [k.qw[i], k.qx[i], k.qy[i], k.qz[i]],
});

export function evaluate(k, t) {
  const n = k.t.length;
  if (n === 0) throw new Error('evaluate: no keyframes');
  if (n === 1 || t <= k.t[0]) return pose(k, 0);
  if (t >= k.t[n - 1]) return pose(k, n - 1);
  const i = segmentIndex(t, k.t);
  const T = k.t[i + 1] - k.t[i];
  if (!(T > 0)) return pose(k, i);
  const u = Math.min(1, Math.max(0, (t - k.t[i]) / T));
  const a = 1 - u;
  const b0 = a * a * a;
  const b1 = 3 * a * a * u;
  const b2 = 3 * a * u * u;
  const b3 = u * u * u;
  const axis = (c, v, vi) => {
    const p0 = k[c][i];
    const p3 = k[c][i + 1];
    const p1 = p0 + (k[v][i] * T) / 3;
    const p2 = p3 - (k[vi][i + 1] * T) / 3;
    return b0 * p0 + b1 * p1 + b2 * p2 + b3 * p3;
  };
  return {
    p: [axis('x', 'vx', 'vix'), axis('y', 'vy', 'viy'), axis('z', 'vz', 'viz')],
    q: slerp([k.qw[i], k.qx[i], k.qy[i], k.qz[i]], [k.qw[i + 1], k.qx[i + 1], k.qy[i + 1], k.qz[i + 1]], u),
  };
}

// The two tangent handles of keyframe i (the Bezier's inner control
// points on either side): [P - V_in T_in/3, P + V T_out/3]; an end keyframe
// has only one, the other equals P.
export function handles(k, i) {
  const n = k.t.length;
  const P = [k.x[i], k.y[i], k.z[i]];
  const V = [k.vx[i], k.vy[i], k.vz[i]];
  const Vin = [k.vix[i], k.viy[i], k.viz[i]];
  const tin = i > 0 ? k.t[i] - k.t[i - 1] : 0;
  const tout = i + 1 < n ? k.t[i + 1] - k.t[i] : 0;
  return [P.map((c, a) => c - (Vin[a] * tin) / 3), P.map((c, a) => c + (V[a] * tout) / 3)];
}
