#include "daemon/session_processor.hpp"

#include <chrono>

#include "daemon/journal.hpp"
#include "daemon/net/outbox.hpp"
#include "emit/emit.hpp"
#include "pipeline/csv.hpp"
#include "pipeline/process.hpp"

namespace wandrec::daemon {
namespace fs = std::filesystem;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::json error_json(const pipeline::ErrorStats& e) {
  return {{"rms", e.rms}, {"max", e.max}, {"count", e.count}};
}
}  // namespace

ProcessOutcome process_session(SessionStore& store, const std::string& id,
                               const DaemonConfig& config, net::Outbox* outbox,
                               const ProgressFn& progress) {
  ProcessOutcome out;
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path dir = store.dir(id);
  auto step = [&](int n, const std::string& what) {
    if (progress) progress(id, n, 4, what);
  };
  try {
    store.update(id, {{"status", "processing"}});
    step(1, "reading journal");
    const JournalContents j = read_journal(dir / "journal.wjl");
    nlohmann::json patch;
    patch["journal"] = {{"records_bytes", j.good_bytes},
                        {"file_bytes", j.total_bytes},
                        {"tail_error", j.tail_error},
                        {"end", j.end ? j.end->reason : "none"}};
    // Samples: time since the first sample; strictly increasing.
    pipeline::Samples samples;
    for (const auto& s : j.samples) {
      if (j.end && s.ts_ns > j.end->ts_ns) continue;
      const double t = static_cast<double>(s.ts_ns - j.samples.front().ts_ns) * 1e-9;
      if (!samples.empty() && t <= samples.back().t) continue;
      pipeline::Sample x;
      x.t = t;
      x.p = s.p;
      x.q = s.q;
      samples.push_back(x);
    }
    out.samples = samples.size();
    patch["samples"] = samples.size();
    if (samples.size() < 2) {
      patch["status"] = "empty";
      patch["processed_utc"] = utc_now_iso();
      store.update(id, patch);
      out.status = "empty";
      return out;
    }
    pipeline::write_samples_csv(dir / "samples.csv", samples,
                                pipeline::CsvWriteOptions{true, false, false});

    // Section marks -> smoothing sections.
    pipeline::Params params = config.pipeline;
    std::vector<std::string> warnings;
    if (!j.marks.empty()) {
      params.sections.clear();
      const std::int64_t t0ns = j.samples.front().ts_ns;
      std::optional<double> open;
      auto close_at = [&](double end) {
        const double start = std::max(0.0, *open);
        end = std::min(end, samples.back().t);
        std::size_t n = 0;
        for (const auto& s : samples) n += (s.t >= start && s.t <= end) ? 1 : 0;
        const int degree = params.section_degree;
        if (end > start && n >= static_cast<std::size_t>(degree) + 2) {
          params.sections.push_back(pipeline::Section{start, end, degree});
        } else {
          warnings.push_back("marked section " + std::to_string(start) + ".." +
                             std::to_string(end) + " s has " + std::to_string(n) +
                             " samples, too few for degree " + std::to_string(degree) +
                             "; dropped");
        }
        open.reset();
      };
      for (const auto& m : j.marks) {
        const double t = static_cast<double>(m.ts_ns - t0ns) * 1e-9;
        if (m.open) {
          open = t;
        } else if (open) {
          close_at(t);
        }
      }
      if (open) close_at(samples.back().t);
    }
    patch["sections"] = nlohmann::json::array();
    for (const auto& s : params.sections) {
      patch["sections"].push_back({{"start", s.start}, {"end", s.end}, {"degree", s.degree}});
    }

    step(2, "pipeline");
    const auto t_pipe = std::chrono::steady_clock::now();
    const pipeline::Result r = pipeline::process(samples, params);
    pipeline::write_outputs(r, params, dir);
    for (const auto& w : r.warnings) warnings.push_back(w);

    step(3, "emitting scripts");
    emit::EmitInput in;
    in.name = config.script_name;
    in.keyframes = r.keyframes;
    in.origin = r.origin;
    in.relative = r.relative;
    in.source = "wandrecd session " + id;
    const auto files = emit::emit_files(in, config.formats, dir / "out");
    const double processing_s = seconds_since(t_pipe);

    nlohmann::json names = nlohmann::json::array();
    for (const auto& f : files) names.push_back(f.filename().string());
    out.keyframes = r.keyframes.size();
    patch["keyframes"] = r.keyframes.size();
    patch["metrics"] = {
        {"input_points", r.metrics.input_points},
        {"outliers_removed", r.metrics.outliers_removed},
        {"kept_points", r.metrics.kept_points},
        {"keyframes", r.metrics.keyframes},
        {"error_vs_optimized_mm", error_json(r.metrics.vs_optimized.position_mm)},
        {"error_vs_input_mm", error_json(r.metrics.vs_input.position_mm)},
        {"orientation_error_vs_optimized_deg", error_json(r.metrics.vs_optimized.orientation_deg)},
    };
    patch["files"] = names;
    patch["warnings"] = warnings;
    nlohmann::json timings = store.read(id)
                                 .value_or(nlohmann::json::object())
                                 .value("timings", nlohmann::json::object());
    timings["processing_s"] = processing_s;
    timings["total_s"] = seconds_since(t0);
    patch["timings"] = timings;
    patch["processed_utc"] = utc_now_iso();

    step(4, "enqueueing upload");
    if (outbox) {
      for (const auto& f : files) outbox->enqueue(id, f);
      patch["status"] = "processed";
    } else {
      patch["status"] = "processed";
      patch["upload"] = "disabled";
    }
    out.files = files.size();
    store.update(id, patch);
    out.status = "processed";
  } catch (const std::exception& e) {
    out.status = "failed";
    out.error = e.what();
    try {
      store.update(id,
                   {{"status", "failed"}, {"error", e.what()}, {"processed_utc", utc_now_iso()}});
    } catch (const std::exception&) {
      // The spool itself is broken; the caller logs out.error.
    }
  }
  return out;
}

}  // namespace wandrec::daemon
