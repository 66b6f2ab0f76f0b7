// SPDX-License-Identifier: MIT
// render_mrs: the framework script method (.mrs, docs/mrscript.md).
#include "emit/emit.hpp"
#include "emit/text.hpp"

namespace wandrec::emit {

using detail::num;

std::string render_mrs(const EmitInput& in) {
  std::string o;
  o += "# " + in.name + ".mrs: wandrec motion script, language in docs/mrscript.md\n";
  o += "mrscript 1\n";
  o += "method " + in.name + " {\n";
  const auto axes = axis_directions(in.frame);
  o += std::string("  # axes: ") + to_string(in.frame) + " frame, x " + axes[0] + ", y " + axes[1] +
       ", z " + axes[2] + ", right-handed\n";
  o += "  units mm s\n";
  o +=
      "  origin " + num(in.origin.x()) + " " + num(in.origin.y()) + " " + num(in.origin.z()) + "\n";
  o += std::string("  frame ") + (in.relative ? "relative" : "absolute") + "\n";
  if (!in.source.empty()) o += "  source " + detail::quoted(in.source) + "\n";
  o += "  call start " + num(in.playback.start) + " scale " + num(in.playback.time_scale) +
       " repeat " + (in.playback.loop ? "loop" : "once") + "\n";
  o += "  # keyframe information part\n";
  o += "  keyframes " + std::to_string(in.keyframes.size()) + " {\n";
  o += "    # t px py pz vx vy vz qw qx qy qz reason [in vx vy vz]\n";
  for (const auto& k : in.keyframes) {
    const auto& s = k.s;
    o += "    " + num(s.t);
    for (int i = 0; i < 3; ++i) o += " " + num(s.p[i]);
    for (int i = 0; i < 3; ++i) o += " " + num(s.v[i]);
    o += " " + num(s.q.w()) + " " + num(s.q.x()) + " " + num(s.q.y()) + " " + num(s.q.z());
    o += std::string(" ") + pipeline::to_string(k.reason);
    if (k.v_in) {
      o += " in";
      for (int i = 0; i < 3; ++i) o += " " + num((*k.v_in)[i]);
    }
    o += "\n";
  }
  o += "  }\n";
  o += "  # interpolation part\n";
  o += "  interpolation {\n";
  o += "    position bezier3\n";
  o += "    orientation slerp\n";
  o += "    outside hold\n";
  o += "  }\n";
  o += "}\n";
  return o;
}

}  // namespace wandrec::emit
