// SPDX-License-Identifier: MIT
#include "daemon/session_processor.hpp"

#include <algorithm>
#include <chrono>

#include "daemon/journal.hpp"
#include "daemon/net/outbox.hpp"
#include "daemon/take_samples.hpp"
#include "emit/emit.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/io/report.hpp"
#include "pipeline/process.hpp"

namespace wandrec::daemon {
namespace fs = std::filesystem;

namespace {
using Clock = std::chrono::steady_clock;

// The outbox refused a file: the take is processed again later.
struct OutboxRefused : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

JournalSummary summarize(const JournalContents& j) {
  return {j.good_bytes, j.total_bytes, j.tail_error, j.end ? j.end->reason : "none"};
}

// The config's pipeline parameters for this take: world coordinates when
// [emit] relative is off (or [pipeline] world asks for them), and the
// take's marked sections (if it has marks) in place of the config's own.
pipeline::Params take_params(const DaemonConfig& config, const JournalContents& j,
                             const pipeline::Samples& samples, std::vector<std::string>& warnings) {
  pipeline::Params params = config.pipeline;
  params.world = params.world || !config.relative;
  if (j.marks.empty()) return params;
  MarkedSections marked =
      sections_from_marks(j.marks, j.samples.front().ts_ns, samples, params.section_degree);
  params.sections = std::move(marked.sections);
  warnings.insert(warnings.end(), marked.warnings.begin(), marked.warnings.end());
  return params;
}

std::vector<SectionRecord> section_records(const std::vector<pipeline::Section>& sections) {
  std::vector<SectionRecord> out;
  out.reserve(sections.size());
  for (const auto& s : sections) out.push_back({s.start, s.end, s.degree});
  return out;
}

std::vector<fs::path> emit_scripts(const pipeline::Result& r, const DaemonConfig& config,
                                   const std::string& id, const fs::path& dir) {
  emit::EmitSettings settings;
  settings.playback = config.playback;
  settings.frame = config.frame.value_or(emit::Frame::Camera);
  settings.gltf_sampling = config.gltf_sampling;
  settings.gltf_mesh = config.gltf_mesh;
  settings.bvh_rate_hz = config.bvh_rate_hz;
  return emit::emit_files(
      emit::input_from(r, config.script_name, "wandrecd session " + id, settings), config.formats,
      dir / "out");
}

// One take through its steps; each step is a member so the outcome and the
// record fill up in one place.
class TakeProcessing {
 public:
  TakeProcessing(SessionStore& store, const std::string& id, const DaemonConfig& config,
                 net::Outbox* outbox, const ProgressFn& progress)
      : store_(store),
        id_(id),
        dir_(store.dir(id)),
        config_(config),
        outbox_(outbox),
        progress_(progress) {}

  ProcessOutcome run() {
    try {
      record_ = store_.processing(id_);
      if (read_samples()) {
        run_pipeline();
        queue_uploads();
      }
    } catch (const OutboxRefused& e) {
      again(e.what());
    } catch (const std::exception& e) {
      fail(e.what());
    }
    return out_;
  }

 private:
  void step(int n, const std::string& what) {
    if (progress_) progress_(id_, n, 4, what);
  }

  // Journal -> samples (and samples.csv for the user); false when there are
  // too few to process (the take is empty).
  bool read_samples() {
    step(1, "reading journal");
    const fs::path path = dir_ / "journal.wjl";
    std::error_code ec;
    if (record_.recovered && (!fs::exists(path, ec) || fs::file_size(path, ec) == 0)) {
      // The daemon stopped between creating the take and its journal's
      // first record: a take without samples, not a failure.
      done_.journal.tail_error = "no journal: the daemon stopped as the take began";
      done_.journal.end = "none";
      store_.empty(id_, done_.journal, 0);
      out_.status = TakeStatus::Empty;
      return false;
    }
    journal_ = read_journal(path);
    done_.journal = summarize(journal_);
    samples_ = samples_from_journal(journal_);
    out_.samples = done_.samples = samples_.size();
    note_losses();
    if (samples_.size() < 2) {
      store_.empty(id_, done_.journal, samples_.size());
      out_.status = TakeStatus::Empty;
      return false;
    }
    pipeline::write_samples_csv(dir_ / "samples.csv", samples_,
                                pipeline::CsvWriteOptions{true, false, false});
    return true;
  }

  // Samples the recorder took that are not in the journal: refused by a
  // full disk (the recorder's count, or after a crash the journal's own L
  // record), or recorded and then lost to a bad record or a power cut
  // (without the recorder's count, after a crash: one per bad record).
  void note_losses() {
    const std::size_t unwritten =
        std::max(record_.samples_unwritten.value_or(0), journal_.refused_samples);
    const std::size_t in_journal = journal_.samples.size();
    const std::size_t missing =
        record_.samples_recorded
            ? (*record_.samples_recorded > in_journal ? *record_.samples_recorded - in_journal : 0)
            : journal_.skipped_records;
    done_.samples_lost = out_.samples_lost = unwritten + missing;
    if (done_.samples_lost == 0) return;
    std::string why;
    if (unwritten) why += std::to_string(unwritten) + " could not be written to the journal";
    if (missing) {
      why += std::string(why.empty() ? "" : ", ") + std::to_string(missing) +
             " missing from the journal";
    }
    if (journal_.skipped_records) {
      why += ", " + std::to_string(journal_.skipped_records) + " bad journal record" +
             (journal_.skipped_records == 1 ? "" : "s") + " skipped";
    }
    done_.warnings.push_back(std::to_string(done_.samples_lost) + " sample" +
                             (done_.samples_lost == 1 ? "" : "s") + " lost: " + why);
  }

  void run_pipeline() {
    const pipeline::Params params = take_params(config_, journal_, samples_, done_.warnings);
    done_.sections = section_records(params.sections);
    step(2, "pipeline");
    const auto t_pipe = Clock::now();
    const pipeline::Result r = pipeline::process(samples_, params);
    nlohmann::json extra = nlohmann::json::object();
    if (record_.frames) extra["frames"] = to_json(*record_.frames);
    pipeline::write_outputs(r, params, dir_, extra);
    done_.warnings.insert(done_.warnings.end(), r.warnings.begin(), r.warnings.end());
    step(3, "emitting scripts");
    files_ = emit_scripts(r, config_, id_, dir_);
    done_.processing_s = seconds_since(t_pipe);
    out_.keyframes = done_.keyframes = r.keyframes.size();
    done_.metrics = pipeline::metrics_json(r.metrics);
    for (const auto& f : files_) done_.files.push_back(f.filename().string());
  }

  // Files into the outbox first, then the record: a crash in between leaves
  // the take "processing", so it is processed (and queued) again.
  void queue_uploads() {
    step(4, "enqueueing upload");
    if (outbox_) {
      try {
        for (const auto& f : files_) outbox_->enqueue(id_, f);
      } catch (const std::invalid_argument&) {
        throw;  // a name the protocol refuses: no retry helps
      } catch (const std::exception& e) {
        throw OutboxRefused(e.what());
      }
    }
    done_.upload_disabled = outbox_ == nullptr;
    done_.total_s = seconds_since(t0_);
    store_.processed(id_, done_);
    out_.files = files_.size();
    out_.status = done_.samples_lost ? TakeStatus::Incomplete : TakeStatus::Processed;
  }

  // Back to recorded, to be processed again (the files it queued are
  // replaced then).
  void again(const std::string& why) {
    out_.status = TakeStatus::Recorded;
    out_.error = why;
    try {
      store_.interrupted(id_);
    } catch (const std::exception&) {
      fail(why);
    }
  }

  void fail(const std::string& why) {
    out_.status = TakeStatus::Failed;
    out_.error = why;
    try {
      store_.failed(id_, why);
    } catch (const std::exception&) {
      // The spool itself is broken (or the take was not processing); the
      // caller logs out.error.
    }
  }

  SessionStore& store_;
  const std::string& id_;
  const fs::path dir_;
  const DaemonConfig& config_;
  net::Outbox* outbox_;
  const ProgressFn& progress_;
  const Clock::time_point t0_ = Clock::now();
  TakeRecord record_;
  JournalContents journal_;
  pipeline::Samples samples_;
  std::vector<fs::path> files_;
  ProcessedTake done_;
  ProcessOutcome out_;
};
}  // namespace

ProcessOutcome process_session(SessionStore& store, const std::string& id,
                               const DaemonConfig& config, net::Outbox* outbox,
                               const ProgressFn& progress) {
  return TakeProcessing(store, id, config, outbox, progress).run();
}

}  // namespace wandrec::daemon
