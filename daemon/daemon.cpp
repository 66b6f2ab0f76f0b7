#include "daemon/daemon.hpp"

#include <spdlog/spdlog.h>

#include <asio/io_context.hpp>
#include <asio/post.hpp>
#include <asio/signal_set.hpp>
#include <asio/steady_timer.hpp>
#include <atomic>
#include <mutex>

#include "daemon/control_server.hpp"
#include "daemon/net/outbox.hpp"
#include "daemon/net/uploader.hpp"
#include "daemon/processing_worker.hpp"
#include "daemon/recorder.hpp"
#include "daemon/service_notify.hpp"
#include "daemon/session_processor.hpp"
#include "daemon/session_store.hpp"
#include "daemon/sources.hpp"
#include "daemon/tracking_stage.hpp"
#include "tracker/camera_model.hpp"
#ifdef WANDREC_HAVE_GPIOD
#include "drivers/gpio/gpio_led.hpp"
#endif
#include "tracker/cube_model.hpp"

namespace wandrec::daemon {

namespace {
// Posts button events to the recorder's io_context.
struct EventPoster final : drivers::EventSink {
  std::function<void(const drivers::ButtonEvent&)> on_event;
  std::function<void(const std::string&)> on_end;
  void push_event(const drivers::ButtonEvent& e) override { on_event(e); }
  void end_of_stream(const std::string& reason) override { on_end(reason); }
};
}  // namespace

struct Daemon::Impl {
  DaemonConfig config;
  DaemonOptions options;
  asio::io_context io;
  Sources sources;  // first: bad replay files fail before the spool is touched
  std::unique_ptr<tracker::CubeTracker> cube_tracker;
  SessionStore store;
  std::unique_ptr<net::Outbox> outbox;
  std::unique_ptr<net::Uploader> uploader;
  std::unique_ptr<ProcessingWorker> worker;
  std::unique_ptr<Recorder> recorder;
  std::unique_ptr<TrackingStage> tracking;
  EventPoster event_poster;
  std::unique_ptr<ControlServer> control;
  std::unique_ptr<ServiceNotify> notify;
#ifdef WANDREC_HAVE_GPIOD
  std::unique_ptr<drivers::GpioLed> led;
#endif
  asio::signal_set signals{io, SIGTERM, SIGINT};
  asio::steady_timer tick{io};

  // Recorder-thread state.
  bool frames_ended = false;
  bool events_ended = false;
  bool shutting_down = false;
  int exit_code = 0;
  std::size_t processed = 0;
  std::size_t failed = 0;

  // Shared with the worker and uploader threads.
  mutable std::mutex progress_mu;
  std::string processing_progress;
  std::string upload_progress;
  std::atomic<std::size_t> upload_failures{0};

  Impl(DaemonConfig c, DaemonOptions o)
      : config(std::move(c)),
        options(o),
        sources(make_sources(config)),
        cube_tracker(std::make_unique<tracker::CubeTracker>(
            tracker::load_cube_model(config.cube_file),
            tracker::load_camera_model(config.camera_file), config.detector)),
        store(config.spool_dir) {
    if (config.server.enabled) {
      outbox = std::make_unique<net::Outbox>(config.spool_dir / "outbox");
      net::UploaderConfig u;
      u.host = config.server.host;
      u.port = config.server.port;
      u.backoff.initial = config.server.backoff_initial;
      u.backoff.max = config.server.backoff_max;
      u.connect_timeout = config.server.connect_timeout;
      u.io_timeout = config.server.io_timeout;
      u.poll_interval = std::chrono::milliseconds(1000);
      u.progress = [this](const net::Job& job, std::uint64_t sent, std::uint64_t total) {
        on_upload_progress(job, sent, total);
      };
      u.on_acked = [this](const net::Job& job, const net::Ack& ack) {
        const std::string hash = net::to_hex(ack.sha256);
        asio::post(io, [this, job, hash] { on_acked(job, hash); });
      };
      u.on_failed = [this](const net::Job& job, const net::ErrorReply& e) {
        ++upload_failures;
        const std::string why = net::to_string(e.code) + ": " + e.message;
        asio::post(io, [this, job, why] { on_upload_failed(job, why); });
      };
      uploader = std::make_unique<net::Uploader>(*outbox, std::move(u));
    }
    worker = std::make_unique<ProcessingWorker>([this](const std::string& id) { process(id); });
    recorder = std::make_unique<Recorder>(io, store, config.buttons, config.journal_sync,
                                          [this](const std::string& id) { worker->enqueue(id); });
    tracking = std::make_unique<TrackingStage>(
        std::move(cube_tracker), sources.lossless,
        [this](std::int64_t ts, const tracker::TrackedPose& pose) {
          const Eigen::Vector3d p = pose.sample.p;
          const Eigen::Quaterniond q = pose.sample.q;
          asio::post(io, [this, ts, p, q] { recorder->on_pose(ts, p, q); });
        },
        [this](const std::string& reason) {
          asio::post(io, [this, reason] { on_frames_ended(reason); });
        });
    event_poster.on_event = [this](const drivers::ButtonEvent& e) {
      asio::post(io, [this, e] {
        if (frames_ended || shutting_down) {
          spdlog::debug("button {} after the end of the camera stream: ignored", e.button);
          return;
        }
        recorder->on_event(e);
      });
    };
    event_poster.on_end = [this](const std::string& reason) {
      asio::post(io, [this, reason] {
        spdlog::info("buttons: {}", reason);
        events_ended = true;
      });
    };
    control =
        std::make_unique<ControlServer>(io, config.control_socket, config.control_group,
                                        [this](const nlohmann::json& req) { return handle(req); });
    notify = std::make_unique<ServiceNotify>(io);
    if (config.led) {
#ifdef WANDREC_HAVE_GPIOD
      led = std::make_unique<drivers::GpioLed>(*config.led);
#else
      throw std::runtime_error("[led]: this wandrecd is built without GPIO support");
#endif
    }
  }

  void show_state() {
    const Activity a = activity();
    notify->status(status_line(a));
#ifdef WANDREC_HAVE_GPIOD
    if (led) {
      drivers::LedState l = drivers::LedState::Idle;
      switch (a.state) {
        case RecorderState::Idle: l = drivers::LedState::Idle; break;
        case RecorderState::Recording: l = drivers::LedState::Recording; break;
        case RecorderState::Processing: l = drivers::LedState::Processing; break;
        case RecorderState::Uploading: l = drivers::LedState::Uploading; break;
      }
      if (!recorder->error().empty()) l = drivers::LedState::Error;
      led->set_state(l);
    }
#endif
  }

  // ---- worker thread ----
  void process(const std::string& id) {
    spdlog::info("session {}: processing", id);
    const ProcessOutcome r = process_session(
        store, id, config, outbox.get(),
        [this](const std::string& sid, int step, int steps, const std::string& what) {
          std::lock_guard lock(progress_mu);
          processing_progress =
              sid + " " + std::to_string(step) + "/" + std::to_string(steps) + " " + what;
          spdlog::info("processing {}: step {}/{} {}", sid, step, steps, what);
        });
    {
      std::lock_guard lock(progress_mu);
      processing_progress.clear();
    }
    if (r.status == "failed") {
      spdlog::error("session {}: processing failed: {}", id, r.error);
    } else if (r.status == "empty") {
      spdlog::warn("session {}: {} samples, nothing to process", id, r.samples);
    } else {
      spdlog::info("session {}: {} samples -> {} keyframes, {} files queued for upload", id,
                   r.samples, r.keyframes, r.files);
    }
    const std::string status = r.status;
    asio::post(io, [this, status] {
      if (status == "failed") ++failed;
      ++processed;
      if (uploader) uploader->notify();
    });
  }

  // ---- uploader thread ----
  void on_upload_progress(const net::Job& job, std::uint64_t sent, std::uint64_t total) {
    const int pct = total ? static_cast<int>(100 * sent / total) : 100;
    std::lock_guard lock(progress_mu);
    const std::string line = job.session_id + "/" + job.name + " " + std::to_string(sent) + "/" +
                             std::to_string(total) + " bytes (" + std::to_string(pct) + "%)";
    if (sent == total) spdlog::info("upload {}", line);
    upload_progress = line;
  }

  // ---- recorder thread ----
  void on_acked(const net::Job& job, const std::string& hash) {
    auto j = store.read(job.session_id);
    if (!j) return;
    nlohmann::json uploaded = j->value("uploaded", nlohmann::json::object());
    uploaded[job.name] = hash;
    bool more = false;
    for (const auto& p : outbox->pending()) {
      if (p.session_id == job.session_id && p.name != job.name) more = true;
    }
    nlohmann::json patch{{"uploaded", uploaded}};
    if (!more && j->value("status", "") == "processed") {
      patch["status"] = "uploaded";
      patch["uploaded_utc"] = utc_now_iso();
      spdlog::info("session {}: uploaded ({} files)", job.session_id, uploaded.size());
    }
    try {
      store.update(job.session_id, patch);
    } catch (const std::exception& e) {
      spdlog::error("session {}: {}", job.session_id, e.what());
    }
  }

  void on_upload_failed(const net::Job& job, const std::string& why) {
    spdlog::error("upload {}/{} rejected: {} (kept in outbox/failed)", job.session_id, job.name,
                  why);
    try {
      auto j = store.read(job.session_id).value_or(nlohmann::json::object());
      nlohmann::json rejected = j.value("upload_rejected", nlohmann::json::object());
      rejected[job.name] = why;
      store.update(job.session_id, {{"status", "upload-failed"}, {"upload_rejected", rejected}});
    } catch (const std::exception& e) {
      spdlog::error("session {}: {}", job.session_id, e.what());
    }
  }

  void on_frames_ended(const std::string& reason) {
    spdlog::info("camera: {}", reason);
    frames_ended = true;
    if (recorder->take_open()) recorder->stop_now("end-of-stream");
  }

  std::size_t pending_uploads() const {
    return outbox ? outbox->pending_count() : 0;
  }

  // What the recorder is doing, from one look at the worker queue and the
  // outbox (a directory scan).
  struct Activity {
    RecorderState state;
    std::size_t processing, uploads;
  };
  Activity activity() const {
    const std::size_t p = worker->busy(), u = pending_uploads();
    return {recorder_state(recorder->take_open(), p, u), p, u};
  }

  nlohmann::json status_json() {
    const Activity a = activity();
    nlohmann::json s;
    s["ok"] = true;
    s["state"] = to_string(a.state);
    s["session"] = recorder->take_open() ? recorder->session() : "";
    s["samples"] = recorder->take_open() ? recorder->samples() : 0;
    s["processing_queue"] = a.processing;
    s["pending_uploads"] = a.uploads;
    {
      std::lock_guard lock(progress_mu);
      s["progress"] = {{"processing", processing_progress}, {"upload", upload_progress}};
    }
    if (uploader) {
      const auto u = uploader->status();
      s["uploader"] = {{"connected", u.connected},
                       {"acked", u.acked},
                       {"failed", u.failed},
                       {"attempt", u.attempt},
                       {"last_error", u.last_error}};
    }
    const auto t = tracking->stats();
    s["camera"] = {{"source", sources.frames->describe()},
                   {"frames", t.frames},
                   {"tracked", t.tracked},
                   {"skipped", t.skipped},
                   {"bad_frames", t.bad_frames},
                   {"ended", frames_ended}};
    s["buttons"] = {{"source", sources.events->describe()}, {"ended", events_ended}};
    s["error"] = recorder->error();
    return s;
  }

  nlohmann::json handle(const nlohmann::json& req) {
    const std::string cmd = req.is_object() ? req.value("cmd", "") : "";
    if (cmd == "status") return status_json();
    if (cmd == "start") {
      if (recorder->take_open()) {
        return {{"ok", false}, {"error", "already recording session " + recorder->session()}};
      }
      const std::string id = recorder->start_now();
      if (id.empty()) return {{"ok", false}, {"error", "cannot start: " + recorder->error()}};
      return {{"ok", true}, {"session", id}};
    }
    if (cmd == "stop") {
      if (!recorder->take_open()) return {{"ok", false}, {"error", "not recording"}};
      return {{"ok", true}, {"session", recorder->stop_now("control")}};
    }
    if (cmd == "sessions") {
      nlohmann::json list = nlohmann::json::array();
      for (const auto& s : store.list()) {
        nlohmann::json e{{"id", s.id}, {"status", s.status}};
        for (const char* k : {"created_utc", "samples", "keyframes", "files", "error"}) {
          if (s.json.contains(k)) e[k] = s.json[k];
        }
        if (s.json.contains("metrics")) e["metrics"] = s.json["metrics"];
        list.push_back(e);
      }
      return {{"ok", true}, {"sessions", list}};
    }
    return {{"ok", false},
            {"error", "unknown command \"" + cmd + "\" (known: status, start, stop, sessions)"}};
  }

  std::string status_line(const Activity& a) {
    std::string line = to_string(a.state);
    if (recorder->take_open()) {
      line += " session " + recorder->session() + ", " + std::to_string(recorder->samples()) +
              " samples";
    }
    if (a.processing) line += ", " + std::to_string(a.processing) + " to process";
    if (a.uploads) line += ", " + std::to_string(a.uploads) + " files to upload";
    return line;
  }

  void recover() {
    for (const auto& s : store.list()) {
      if (s.status == "recording") {
        spdlog::warn("session {}: found unfinished after a crash; recovering its journal", s.id);
        store.update(s.id,
                     {{"status", "recorded"}, {"recovered", true}, {"end_reason", "recovered"}});
        worker->enqueue(s.id);
      } else if (s.status == "processed" && outbox) {
        // Every job of it left the outbox (acked) but the daemon stopped
        // before noting it: it is uploaded.
        bool left = false;
        for (const auto& j : outbox->pending()) left = left || j.session_id == s.id;
        for (const auto& j : outbox->failed()) left = left || j.session_id == s.id;
        if (!left) store.update(s.id, {{"status", "uploaded"}});
      } else if (s.status == "recorded" || s.status == "processing") {
        spdlog::info("session {}: {} at shutdown; processing it now", s.id, s.status);
        worker->enqueue(s.id);
      }
    }
  }

  bool work_done() const {
    // Only a replayed camera ends; live sources never make `once` exit.
    if (!frames_ended || recorder->take_open() || worker->busy() != 0 || pending_uploads() != 0) {
      return false;
    }
    // Acks are recorded in session.json on this thread after the outbox let
    // go of the job: wait until every session shows its final status.
    for (const auto& s : store.list()) {
      if (s.status == "recording" || s.status == "recorded" || s.status == "processing") {
        return false;
      }
      if (uploader && s.status == "processed") return false;
    }
    return true;
  }

  void arm_tick() {
    tick.expires_after(std::chrono::milliseconds(200));
    tick.async_wait([this](const std::error_code& ec) {
      if (ec || shutting_down) return;
      show_state();
      if (options.once && work_done()) {
        spdlog::info("input ended and every session is processed{}; exiting",
                     uploader ? " and uploaded" : "");
        if (failed > 0 || upload_failures > 0) exit_code = 1;
        shutdown();
        return;
      }
      arm_tick();
    });
  }

  // Phase 1: stop the sources (joins their threads); the poses and events
  // they posted are still queued. Phase 2 (posted behind them): end the take.
  void shutdown() {
    if (shutting_down) return;
    shutting_down = true;
    notify->stopping();
    spdlog::info("shutting down");
    sources.frames->stop();
    sources.events->stop();
    tracking->stop();
    asio::post(io, [this] {
      if (recorder->take_open()) {
        const std::string id = recorder->stop_now("shutdown");
        spdlog::info("session {}: journal closed at shutdown", id);
      }
      control->stop();
      signals.cancel();
      tick.cancel();
      io.stop();
    });
  }

  int run() {
    recover();
    if (uploader) uploader->start();
    signals.async_wait([this](const std::error_code& ec, int sig) {
      if (ec) return;
      spdlog::info("signal {}", sig == SIGTERM ? "SIGTERM" : "SIGINT");
      shutdown();
    });
    sources.events->start(event_poster);
    sources.frames->start(*tracking);
    // Ready only now: a control request is answered, and READY=1 sent, once
    // buttons and camera are live (a press before this would be lost).
    control->start();
    spdlog::info("wandrecd ready: camera {}, buttons {}, control socket {}",
                 sources.frames->describe(), sources.events->describe(),
                 config.control_socket.string());
    notify->ready();
    notify->status(status_line(activity()));
    arm_tick();
    io.run();
    // io stopped: the worker finishes its job, the uploader its frame.
    worker->stop();
    if (uploader) uploader->stop();
    return exit_code;
  }
};

Daemon::Daemon(DaemonConfig config, DaemonOptions options)
    : impl_(std::make_unique<Impl>(std::move(config), options)) {}

Daemon::~Daemon() {
  if (impl_) {
    impl_->sources.frames->stop();
    impl_->sources.events->stop();
    impl_->tracking->stop();
    impl_->worker->stop();
    if (impl_->uploader) impl_->uploader->stop();
  }
}

int Daemon::run() {
  return impl_->run();
}

}  // namespace wandrec::daemon
