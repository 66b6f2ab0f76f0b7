// SPDX-License-Identifier: MIT
// render_lua: the motion method as a self-contained Lua 5.4 module.
#include "emit/emit.hpp"
#include "emit/text.hpp"

namespace wandrec::emit {

namespace {

// The interpolation part, the same arithmetic as pipeline/bezier.cpp and
// Eigen's slerp (kept in one literal so the module is self-contained).
constexpr const char* kLuaInterpolation = R"LUA(
-- interpolation part ------------------------------------------------------
-- Between keyframes k0 and k1 (T = t1 - t0, u = (t - t0) / T) the position
-- is the cubic Bezier with P1 = P0 + V0*T/3 and P2 = P3 - V3*T/3, V0 the
-- velocity leaving k0 and V3 the one arriving at k1 (its entries 12..14 when
-- it has split tangents, else 5..7); the orientation is slerp along the
-- shorter arc. Outside the table the end keyframe is held.
local EPS_ONE = 1.0 - 2.220446049250313e-16

local function slerp(a, b, u)
  local d = a[8] * b[8] + a[9] * b[9] + a[10] * b[10] + a[11] * b[11]
  local ad = math.abs(d)
  local s0, s1
  if ad >= EPS_ONE then
    s0, s1 = 1.0 - u, u
  else
    local theta = math.acos(ad)
    local st = math.sin(theta)
    s0 = math.sin((1.0 - u) * theta) / st
    s1 = math.sin(u * theta) / st
  end
  if d < 0.0 then s1 = -s1 end
  local w = s0 * a[8] + s1 * b[8]
  local x = s0 * a[9] + s1 * b[9]
  local y = s0 * a[10] + s1 * b[10]
  local z = s0 * a[11] + s1 * b[11]
  local n = math.sqrt(w * w + x * x + y * y + z * z)
  if n > 0.0 then w, x, y, z = w / n, x / n, y / n, z / n end
  return { w = w, x = x, y = y, z = z }
end

local function hold(k)
  return { p = { k[2], k[3], k[4] }, v = { k[5], k[6], k[7] },
           q = { w = k[8], x = k[9], y = k[10], z = k[11] } }
end

local function segment(k0, k1, t)
  local T = k1[1] - k0[1]
  local u = (t - k0[1]) / T
  if u < 0.0 then u = 0.0 elseif u > 1.0 then u = 1.0 end
  local a = 1.0 - u
  local b0, b1, b2, b3 = a * a * a, 3.0 * a * a * u, 3.0 * a * u * u, u * u * u
  local p, v = {}, {}
  local vin = k1[12] and 11 or 4
  for i = 1, 3 do
    local p0 = k0[1 + i]
    local p1 = k0[1 + i] + k0[4 + i] * (T / 3.0)
    local p2 = k1[1 + i] - k1[vin + i] * (T / 3.0)
    local p3 = k1[1 + i]
    p[i] = b0 * p0 + b1 * p1 + b2 * p2 + b3 * p3
    v[i] = (3.0 * a * a * (p1 - p0) + 6.0 * a * u * (p2 - p1) + 3.0 * u * u * (p3 - p2)) / T
  end
  return { p = p, v = v, q = slerp(k0, k1, u) }
end

-- The keyframe information part is advanced as time passes: `cursor` is the
-- current pair (cursor, cursor + 1); a jump back in time searches again.
local cursor = 1

-- Pose at method time t (s): { p = {x, y, z} mm, v = {x, y, z} mm/s,
-- q = {w, x, y, z} }, positions in the keyframe frame (see M.relative).
-- A time that is not a finite number raises an error.
function M.evaluate(t)
  if math.type(t) ~= "float" and math.type(t) ~= "integer" or t ~= t or t == math.huge
      or t == -math.huge then
    error("evaluate: time is not a finite number: " .. tostring(t), 2)
  end
  local K = M.keyframes
  local n = #K
  if n == 1 or t <= K[1][1] then return hold(K[1]) end
  if t >= K[n][1] then return hold(K[n]) end
  if t < K[cursor][1] then
    local lo, hi = 1, n
    while hi - lo > 1 do
      local mid = (lo + hi) // 2
      if K[mid][1] <= t then lo = mid else hi = mid end
    end
    cursor = lo
  end
  while cursor < n - 1 and K[cursor + 1][1] <= t do cursor = cursor + 1 end
  return segment(K[cursor], K[cursor + 1], t)
end

-- Method time for the caller's clock time `now` (s) under M.call.
function M.method_time(now)
  local K = M.keyframes
  local t0, t1 = K[1][1], K[#K][1]
  local d = (now - M.call.start) * M.call.scale
  local span = t1 - t0
  if M.call.loop and span > 0.0 then
    d = math.fmod(d, span)
    if d < 0.0 then d = d + span end
  end
  return t0 + d
end

-- What a server playing the method shows at clock time `now`.
function M.play(now)
  return M.evaluate(M.method_time(now))
end

-- World position of a pose: origin (or `anchor`) + p when relative.
function M.world(pose, anchor)
  if not M.relative then return { pose.p[1], pose.p[2], pose.p[3] } end
  local o = anchor or M.origin
  return { o[1] + pose.p[1], o[2] + pose.p[2], o[3] + pose.p[3] }
end

return M
)LUA";

}  // namespace

std::string render_lua(const EmitInput& in) {
  using detail::lua_num;
  std::string o;
  o += "-- " + in.name + ".lua: wandrec motion method (docs/emitters.md), Lua 5.4.\n";
  o += "-- local m = require(\"" + in.name + "\"); local pose = m.play(now)\n";
  o += "-- Units: mm, mm/s, s; orientation unit quaternions {w, x, y, z}.\n";
  o += "local M = {}\n";
  o += "M.name = " + detail::quoted(in.name) + "\n";
  o += "M.units = { length = \"mm\", time = \"s\" }\n";
  const auto axes = axis_directions(in.frame);
  o += std::string("M.axes = { frame = \"") + to_string(in.frame) + "\", x = \"" + axes[0] +
       "\", y = \"" + axes[1] + "\", z = \"" + axes[2] + "\", handedness = \"right\" }\n";
  o += "M.source = " + detail::quoted(in.source) + "\n";
  o += "M.origin = { " + detail::join3(in.origin, &lua_num) + " }\n";
  o += std::string("M.relative = ") + (in.relative ? "true" : "false") + "\n";
  o += "M.call = { start = " + lua_num(in.playback.start) +
       ", scale = " + lua_num(in.playback.time_scale) +
       ", loop = " + (in.playback.loop ? "true" : "false") + " }\n";
  o += "\n-- keyframe information part ---------------------------------------------\n";
  o += "-- { t, px, py, pz, vx, vy, vz, qw, qx, qy, qz [, in vx, vy, vz] }\n";
  o += "M.keyframes = {\n";
  for (const auto& k : in.keyframes) {
    const auto& s = k.s;
    o += "  { " + lua_num(s.t) + ", " + detail::join3(s.p, &lua_num) + ", " +
         detail::join3(s.v, &lua_num) + ", " + lua_num(s.q.w()) + ", " + lua_num(s.q.x()) + ", " +
         lua_num(s.q.y()) + ", " + lua_num(s.q.z());
    if (k.v_in) o += ", " + detail::join3(*k.v_in, &lua_num);
    o += " },\n";
  }
  o += "}\n";
  o += kLuaInterpolation;
  return o;
}

}  // namespace wandrec::emit
