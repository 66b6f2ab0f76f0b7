// SPDX-License-Identifier: MIT
// render_json / render_csv_*: keyframes and the densely sampled curve for
// tools and plots. Every number through format_double. The CSV tables are
// the pipeline's own layouts (pipeline/io/csv.hpp): the keyframe table of
// keyframes.csv, and the curve as a sample file that `wandrec process`
// reads back.
#include "emit/emit.hpp"
#include "emit/text.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/io/csv.hpp"

namespace wandrec::emit {

namespace {

using detail::num;

std::string quat_wxyz(const Eigen::Quaterniond& q, const char* sep) {
  return num(q.w()) + sep + num(q.x()) + sep + num(q.y()) + sep + num(q.z());
}

std::string vec(const Eigen::Vector3d& v, const char* sep) {
  return num(v.x()) + sep + num(v.y()) + sep + num(v.z());
}

}  // namespace

std::string render_json(const EmitInput& in) {
  using detail::json_string;
  std::string o;
  o += "{\n";
  o += "  \"format\": \"wandrec-motion\",\n";
  o += "  \"version\": 1,\n";
  o += "  \"name\": " + json_string(in.name) + ",\n";
  o += "  \"source\": " + json_string(in.source) + ",\n";
  o += "  \"units\": {\"length\": \"mm\", \"time\": \"s\", \"velocity\": \"mm/s\", "
       "\"orientation\": \"unit quaternion [w, x, y, z]\"},\n";
  const auto axes = axis_directions(in.frame);
  o += std::string("  \"axes\": {\"frame\": \"") + to_string(in.frame) + "\", \"x\": \"" + axes[0] +
       "\", \"y\": \"" + axes[1] + "\", \"z\": \"" + axes[2] + "\", \"handedness\": \"right\"},\n";
  o += "  \"origin\": [" + vec(in.origin, ", ") + "],\n";
  o += std::string("  \"relative\": ") + (in.relative ? "true" : "false") + ",\n";
  o += "  \"call\": {\"start\": " + num(in.playback.start) +
       ", \"scale\": " + num(in.playback.time_scale) +
       ", \"loop\": " + (in.playback.loop ? "true" : "false") + "},\n";
  o += "  \"interpolation\": {\"position\": \"bezier3\", \"orientation\": \"slerp\", \"outside\": "
       "\"hold\"},\n";
  o += "  \"keyframes\": [\n";
  for (std::size_t i = 0; i < in.keyframes.size(); ++i) {
    const auto& k = in.keyframes[i];
    o += "    {\"t\": " + num(k.s.t) + ", \"p\": [" + vec(k.s.p, ", ") + "], \"v\": [" +
         vec(k.s.v, ", ") + "], ";
    if (k.v_in) o += "\"v_in\": [" + vec(*k.v_in, ", ") + "], ";
    o += "\"q\": [" + quat_wxyz(k.s.q, ", ") + "], \"index\": " + std::to_string(k.index) +
         ", \"reason\": \"" + pipeline::to_string(k.reason) + "\"}";
    o += i + 1 < in.keyframes.size() ? ",\n" : "\n";
  }
  o += "  ],\n";
  o += "  \"curve\": {\"rate_hz\": " + num(in.curve_rate_hz) + ", \"samples\": [\n";
  const auto times = curve_times(in);
  for (std::size_t i = 0; i < times.size(); ++i) {
    const auto c = pipeline::evaluate(in.keyframes, times[i]);
    o += "    {\"t\": " + num(times[i]) + ", \"p\": [" + vec(c.p, ", ") + "], \"v\": [" +
         vec(c.v, ", ") + "], \"q\": [" + quat_wxyz(c.q, ", ") + "]}";
    o += i + 1 < times.size() ? ",\n" : "\n";
  }
  o += "  ]}\n";
  o += "}\n";
  return o;
}

std::string render_csv_keyframes(const EmitInput& in) {
  return pipeline::format_keyframes_csv(in.keyframes);
}

std::string render_csv_curve(const EmitInput& in) {
  pipeline::Samples curve;
  for (double t : curve_times(in)) {
    const auto c = pipeline::evaluate(in.keyframes, t);
    pipeline::Sample s;
    s.t = t;
    s.p = c.p;
    s.v = c.v;
    s.q = c.q;
    curve.push_back(s);
  }
  return pipeline::format_samples_csv(curve);
}

}  // namespace wandrec::emit
