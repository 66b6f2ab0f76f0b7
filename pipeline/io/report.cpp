// SPDX-License-Identifier: MIT
#include "pipeline/io/report.hpp"

#include <stdexcept>

#include "common/atomic_file.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/io/params_io.hpp"

namespace wandrec::pipeline {

nlohmann::json metrics_json(const Metrics& m) {
  auto stats = [](const ErrorStats& e) {
    return nlohmann::json{{"rms", e.rms}, {"max", e.max}, {"count", e.count}};
  };
  return {{"input_points", m.input_points},
          {"outliers_removed", m.outliers_removed},
          {"kept_points", m.kept_points},
          {"keyframes", m.keyframes},
          {"compression_ratio", m.compression_ratio},
          {"error_vs_optimized_mm", stats(m.vs_optimized.position_mm)},
          {"error_vs_input_mm", stats(m.vs_input.position_mm)},
          {"orientation_error_vs_optimized_deg", stats(m.vs_optimized.orientation_deg)},
          {"orientation_error_vs_input_deg", stats(m.vs_input.orientation_deg)}};
}

nlohmann::json sections_json(const Result& r) {
  nlohmann::json secs = nlohmann::json::array();
  for (const SectionFit& f : r.sections) {
    secs.push_back({{"start", f.section.start},
                    {"end", f.section.end},
                    {"degree", f.section.degree},
                    {"first", f.first},
                    {"samples", f.count},
                    {"joint_continuity_to_next", f.joined_to_next},
                    {"rms_residual_mm", f.rms_residual_mm}});
  }
  return secs;
}

nlohmann::json report_json(const Result& r, const Params& params) {
  nlohmann::json j = metrics_json(r.metrics);
  j["outlier_indices"] = r.outlier_indices;
  nlohmann::json reasons = nlohmann::json::object();
  for (KeyframeReason k : kKeyframeReasons) reasons[to_string(k)] = 0;
  for (const Keyframe& k : r.keyframes)
    reasons[to_string(k.reason)] = reasons[to_string(k.reason)].get<int>() + 1;
  j["keyframe_reasons"] = reasons;
  j["origin_mm"] = {r.origin.x(), r.origin.y(), r.origin.z()};
  j["relative"] = r.relative;
  j["start_time_s"] = r.start_time_s;
  j["duration_s"] = r.input.empty() ? 0.0 : r.input.back().t;
  j["sections_fitted"] = sections_json(r);
  // The automatic sections' length, and whether it was chosen from the data.
  j["section_length_s"] = r.section_length_s;
  j["section_length_chosen"] = r.section_length_chosen;
  auto vec = [](const Eigen::Vector3d& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
  nlohmann::json breaks = nlohmann::json::array();
  for (const Break& b : r.breaks) {
    breaks.push_back({{"index", b.index},
                      {"t", b.t},
                      {"kind", to_string(b.kind)},
                      {"score", b.score},
                      {"jump_mm_s", vec(b.jump)},
                      {"v_in_mm_s", vec(b.v_in)},
                      {"v_out_mm_s", vec(b.v_out)}});
  }
  j["breaks"] = breaks;
  j["warnings"] = r.warnings;
  j["parameters"] = params_to_json(params);
  return j;
}

void write_outputs(const Result& r, const Params& params, const std::filesystem::path& dir,
                   const nlohmann::json& extra) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot create directory: " + ec.message());
  write_samples_csv(dir / "optimized.csv", r.optimized);
  write_keyframes_csv(dir / "keyframes.csv", r.keyframes);
  write_samples_csv(dir / "reproduced.csv", r.reproduced);
  nlohmann::json report = report_json(r, params);
  report.update(extra);
  write_file_atomic(dir / "report.json", report.dump(2) + "\n");
}

}  // namespace wandrec::pipeline
