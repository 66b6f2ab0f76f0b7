// SPDX-License-Identifier: MIT
#include "daemon/daemon.hpp"

#include <spdlog/spdlog.h>

#include <asio/io_context.hpp>
#include <asio/post.hpp>
#include <asio/signal_set.hpp>
#include <asio/steady_timer.hpp>
#include <atomic>
#include <set>

#include "daemon/control_commands.hpp"
#include "daemon/control_server.hpp"
#include "daemon/graph/graph.hpp"
#include "daemon/graph/latest_frame_slot.hpp"
#include "daemon/graph/luma_converter.hpp"
#include "daemon/graph/recorder_inbox.hpp"
#include "daemon/graph/tracker_sink.hpp"
#include "daemon/led_state.hpp"
#include "daemon/net/live_publisher.hpp"
#include "daemon/net/outbox.hpp"
#include "daemon/net/uploader.hpp"
#include "daemon/outbox_view.hpp"
#include "daemon/processing_worker.hpp"
#include "daemon/recorder.hpp"
#include "daemon/service_notify.hpp"
#include "daemon/session_processor.hpp"
#include "daemon/session_store.hpp"
#include "daemon/sources.hpp"
#include "daemon/spool_lock.hpp"
#include "daemon/work_progress.hpp"
#include "drivers/registry.hpp"
#include "tracker/camera_model.hpp"
#include "tracker/cube_model.hpp"

namespace wandrec::daemon {

namespace {
// A take the outbox refused is processed again after this.
constexpr std::chrono::seconds kReprocessDelay{5};

net::UploaderConfig uploader_config(const ServerSettings& s) {
  net::UploaderConfig u;
  u.host = s.host;
  u.port = s.port;
  u.tls = s.tls;
  u.client = s.client;
  u.backoff.initial = s.backoff_initial;
  u.backoff.max = s.backoff_max;
  u.connect_timeout = s.connect_timeout;
  u.io_timeout = s.io_timeout;
  u.poll_interval = std::chrono::milliseconds(1000);
  return u;
}
std::unique_ptr<net::LivePublisher> make_live_publisher(const LiveStreamSettings& m) {
  net::LiveOptions o;
  o.mqtt = m.broker;
  if (!m.password_file.empty())
    o.mqtt.password = net::read_password_file(m.password_file.string(), "mqtt.password_file");
  o.topic = "wandrec/live/" + m.client + "/pose";
  o.max_rate_hz = m.rate_hz;
  spdlog::info("live pose stream: {} on MQTT broker {}:{} ({}), up to {} Hz", o.topic, o.mqtt.host,
               o.mqtt.port, o.mqtt.ca_file.empty() ? "plain TCP" : "TLS", o.max_rate_hz);
  return std::make_unique<net::LivePublisher>(std::move(o));
}

net::LivePose live_pose(std::int64_t ts_ns, const pipeline::Sample& s, const std::string& session) {
  net::LivePose p;
  p.t_ns = ts_ns;
  p.position_mm = {s.p.x(), s.p.y(), s.p.z()};
  p.quaternion = {s.q.w(), s.q.x(), s.q.y(), s.q.z()};
  p.recording = !session.empty();
  p.session = session;
  return p;
}
}  // namespace

struct Daemon::Impl {
  DaemonConfig config;
  DaemonOptions options;
  asio::io_context io;
  Sources sources;  // first: bad replay files fail before the spool is touched
  std::unique_ptr<tracker::CubeTracker> cube_tracker;
  SpoolLock spool_lock;  // before the store: one daemon per spool
  SessionStore store;
  std::unique_ptr<net::Outbox> outbox;
  std::unique_ptr<OutboxView> outbox_view;  // the recorder thread's listings
  WorkProgress progress;
  std::unique_ptr<Recorder> recorder;
  std::unique_ptr<net::LivePublisher> live;  // [mqtt]: outlives the graph's poses
  // The stages, stopped in one order by graph.stop() (graph.hpp); after the
  // parts above so those outlive every node.
  Graph graph;
  net::Uploader* uploader = nullptr;
  ProcessingWorker* worker = nullptr;
  RecorderInbox* inbox = nullptr;
  TrackerSink* tracker = nullptr;
  LatestFrameSlot* slot = nullptr;
  LumaConverter* converter = nullptr;
  drivers::FrameSource* camera = nullptr;
  drivers::EventSource* buttons = nullptr;
  std::unique_ptr<ControlCommands> commands;
  std::unique_ptr<ControlServer> control;
  std::unique_ptr<ServiceNotify> notify;
  std::unique_ptr<drivers::StatusLed> led;
  asio::signal_set signals{io, SIGTERM, SIGINT};
  asio::steady_timer tick{io};

  // Recorder-thread state.
  bool shutting_down = false;
  int exit_code = 0;
  std::size_t failed = 0;
  std::atomic<std::size_t> upload_failures{0};
  // Takes whose last ack could not be settled (the outbox could not be
  // listed): the tick tries again.
  std::set<std::string> unsettled;
  std::size_t handler_errors = 0;

  Impl(DaemonConfig c, DaemonOptions o)
      : config(std::move(c)),
        options(o),
        sources(make_sources(config)),
        cube_tracker(std::make_unique<tracker::CubeTracker>(
            tracker::load_cube_model(config.cube_file),
            tracker::load_camera_model(config.camera_file), config.detector)),
        spool_lock(config.spool_dir),
        store(config.spool_dir) {
    // The emitted files state the frame the tracker's poses are in.
    config.frame = emit_frame(config, cube_tracker->camera().world_from_camera.has_value());
    if (config.server.enabled) {
      outbox = std::make_unique<net::Outbox>(config.spool_dir / "outbox");
      outbox_view = std::make_unique<OutboxView>(*outbox);
    }
    recorder = std::make_unique<Recorder>(io, store, config.buttons, config.journal_sync,
                                          [this](const std::string& id) { worker->enqueue(id); });
    if (config.mqtt) live = make_live_publisher(*config.mqtt);
    build_graph();
    if (live) {
      inbox->set_pose_observer(
          [p = live.get()](std::int64_t ts, const pipeline::Sample& s, const std::string& session) {
            p->offer(live_pose(ts, s, session));
          });
    }
    commands = std::make_unique<ControlCommands>(DaemonParts{
        *recorder, store, *worker, outbox_view.get(), uploader, progress, *converter, *slot,
        *tracker, *inbox, camera->describe(), buttons->describe(), live.get(), camera});
    recorder->set_frame_counts(
        [this] { return frame_counts(*converter, *slot, *tracker, camera); });
    control = std::make_unique<ControlServer>(
        io, config.control_socket, config.control_group,
        [this](const nlohmann::json& req) { return commands->handle(req); });
    notify = std::make_unique<ServiceNotify>(io);
    led = drivers::make_status_led(config.status_led);
  }

  // Downstream first (graph.hpp): uploads, processing, then the capture
  // chain camera -> converter -> slot -> tracker -> inbox -> recorder.
  void build_graph() {
    if (outbox) uploader = &graph.adopt("uploader", make_uploader());
    worker = &graph.emplace<ProcessingWorker>([this](const std::string& id) { process(id); });
    inbox = &graph.emplace<RecorderInbox>(io, *recorder);
    tracker = &graph.emplace<TrackerSink>(std::move(cube_tracker), inbox->poses());
    slot = &graph.emplace<LatestFrameSlot>(*tracker, sources.lossless);
    converter = &graph.emplace<LumaConverter>(*slot);
    buttons = &graph.adopt("buttons", std::move(sources.events));
    camera = &graph.adopt("camera", std::move(sources.frames));
  }

  std::unique_ptr<net::Uploader> make_uploader() {
    net::UploaderConfig u = uploader_config(config.server);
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
    return std::make_unique<net::Uploader>(*outbox, std::move(u));
  }

  void show_state() {
    const Activity a = commands->activity();
    notify->status(commands->status_line(a));
    if (led) led->set_state(led_state(a.state, !recorder->error().empty()));
  }

  // ---- worker thread ----
  void process(const std::string& id) {
    spdlog::info("session {}: processing", id);
    const ProcessOutcome r = process_session(
        store, id, config, outbox.get(),
        [this](const std::string& sid, int step, int steps, const std::string& what) {
          progress.set_processing(sid + " " + std::to_string(step) + "/" + std::to_string(steps) +
                                  " " + what);
          spdlog::info("processing {}: step {}/{} {}", sid, step, steps, what);
        });
    progress.set_processing("");
    if (r.status == TakeStatus::Recorded) {
      spdlog::warn("session {}: outbox: {}; processing it again in {} s", id, r.error,
                   kReprocessDelay.count());
      asio::post(io, [this, id] { reprocess_later(id); });
      return;
    }
    if (r.status == TakeStatus::Failed) {
      spdlog::error("session {}: processing failed: {}", id, r.error);
    } else if (r.status == TakeStatus::Incomplete) {
      spdlog::warn(
          "session {}: {} samples lost; {} samples -> {} keyframes, {} files queued for "
          "upload (status incomplete)",
          id, r.samples_lost, r.samples, r.keyframes, r.files);
    } else if (r.status == TakeStatus::Empty) {
      spdlog::warn("session {}: {} samples, nothing to process", id, r.samples);
    } else {
      spdlog::info("session {}: {} samples -> {} keyframes, {} files queued for upload", id,
                   r.samples, r.keyframes, r.files);
    }
    const TakeStatus status = r.status;
    asio::post(io, [this, status, id] {
      if (status == TakeStatus::Failed || status == TakeStatus::Incomplete) ++failed;
      if (status == TakeStatus::Processed) settle_upload(id);
      if (uploader) uploader->notify();
    });
  }

  // ---- recorder thread ----
  void reprocess_later(const std::string& id) {
    auto timer = std::make_shared<asio::steady_timer>(io, kReprocessDelay);
    timer->async_wait([this, id, timer](const std::error_code& ec) {
      if (!ec && !shutting_down) worker->enqueue(id);
    });
  }

  // ---- uploader thread ----
  void on_upload_progress(const net::Job& job, std::uint64_t sent, std::uint64_t total) {
    const int pct = total ? static_cast<int>(100 * sent / total) : 100;
    const std::string line = job.session_id + "/" + job.name + " " + std::to_string(sent) + "/" +
                             std::to_string(total) + " bytes (" + std::to_string(pct) + "%)";
    if (sent == total) spdlog::info("upload {}", line);
    progress.set_upload(line);
  }

  // ---- recorder thread ----
  // No file of the take other than `except` waits in the outbox; nullopt
  // when the outbox cannot be listed (the take is settled later).
  // A file of the take in outbox/failed/ (rejected, or found corrupt on
  // disk) means it is never done.
  std::optional<bool> outbox_done(const std::string& id, const std::string& except = "") {
    const auto pending = outbox_view->pending();
    const auto failed_jobs = outbox_view->failed();
    if (!pending || !failed_jobs) {
      unsettled.insert(id);
      return std::nullopt;
    }
    for (const auto& p : *pending) {
      if (p.session_id == id && p.name != except) return false;
    }
    for (const auto& f : *failed_jobs) {
      if (f.session_id == id) return false;
    }
    return true;
  }

  void on_acked(const net::Job& job, const std::string& hash) {
    try {
      const TakeRecord r = store.acked(job.session_id, job.name, hash,
                                       outbox_done(job.session_id, job.name).value_or(false));
      if (r.status == TakeStatus::Uploaded) {
        spdlog::info("session {}: uploaded ({} files)", job.session_id, r.uploaded.size());
      }
    } catch (const std::exception& e) {
      spdlog::error("session {}: {}", job.session_id, e.what());
    }
  }

  // Every file was acked while the take was still being processed (its
  // record is written after its files are queued): note it uploaded now.
  void settle_upload(const std::string& id) {
    if (!outbox || !outbox_done(id).value_or(false)) return;
    unsettled.erase(id);
    try {
      const auto r = store.read(id);
      if (!r || r->status != TakeStatus::Processed) return;
      store.uploaded(id);
      spdlog::info("session {}: uploaded", id);
    } catch (const std::exception& e) {
      spdlog::error("session {}: {}", id, e.what());
    }
  }

  void on_upload_failed(const net::Job& job, const std::string& why) {
    spdlog::error("upload {}/{} rejected: {} (kept in outbox/failed)", job.session_id, job.name,
                  why);
    try {
      store.upload_failed(job.session_id, job.name, why);
    } catch (const std::exception& e) {
      spdlog::error("session {}: {}", job.session_id, e.what());
    }
  }

  void recover() {
    for (const auto& s : store.list()) {
      if (s.status == TakeStatus::Recording) {
        spdlog::warn("session {}: found unfinished after a crash; recovering its journal", s.id);
        store.recovered(s.id);
        worker->enqueue(s.id);
      } else if (s.status == TakeStatus::Processed && outbox) {
        // Every job of it left the outbox (acked) but the daemon stopped
        // before noting it: it is uploaded.
        const std::optional<bool> done = outbox_done(s.id);
        if (!done) continue;  // the outbox cannot be listed: settled later
        if (*done) {
          store.uploaded(s.id);
          continue;
        }
        // A job moved to failed/ just before a crash, the take not yet told.
        for (const auto& j : outbox_view->failed().value_or(std::vector<net::Job>{})) {
          if (j.session_id == s.id && !s.upload_rejected.count(j.name))
            on_upload_failed(j, outbox->failed_reason(j));
        }
      } else if (s.status == TakeStatus::Recorded || s.status == TakeStatus::Processing) {
        spdlog::info("session {}: {} at shutdown; processing it now", s.id, to_string(s.status));
        if (s.status == TakeStatus::Processing) store.interrupted(s.id);
        worker->enqueue(s.id);
      }
    }
  }

  bool work_done() {
    // Only a replayed camera ends; live sources never make `once` exit.
    if (!inbox->frames_ended() || recorder->take_open() || worker->busy() != 0 ||
        !unsettled.empty()) {
      return false;
    }
    if (outbox) {
      const auto pending = outbox_view->pending();
      if (!pending || !pending->empty()) return false;
    }
    // Acks are recorded in session.json on this thread after the outbox let
    // go of the job: wait until every session shows its final status.
    for (const auto& s : store.list()) {
      if (awaits_processing(s.status)) return false;
      if (uploader && s.status == TakeStatus::Processed) return false;
    }
    return true;
  }

  void arm_tick() {
    tick.expires_after(std::chrono::milliseconds(200));
    tick.async_wait([this](const std::error_code& ec) {
      if (ec || shutting_down) return;
      try {
        show_state();
        const std::set<std::string> retry = unsettled;
        for (const auto& id : retry) settle_upload(id);
        if (options.once && work_done()) {
          spdlog::info("input ended and every session is processed{}; exiting",
                       uploader ? " and uploaded" : "");
          if (failed > 0 || upload_failures > 0) exit_code = 1;
          shutdown();
          return;
        }
      } catch (const std::exception& e) {
        ++handler_errors;
        spdlog::error("status tick: {} (trying again)", e.what());
      }
      arm_tick();
    });
  }

  // The one way down (io thread). The graph stops every stage in order:
  // the sources (their threads joined), the converter, the slot and the
  // tracker (detection thread joined), the inbox (later button events are
  // ignored), the processing worker (its running take finished) and the
  // uploader. The poses they posted are still queued: behind them the open
  // take is ended, then the control socket closes and io stops.
  void shutdown() {
    if (shutting_down) return;
    shutting_down = true;
    notify->stopping();
    spdlog::info("shutting down");
    graph.stop();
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
    buttons->start(inbox->buttons());
    camera->start(*converter);
    // Ready only now: a control request is answered, and READY=1 sent, once
    // buttons and camera are live (a press before this would be lost).
    control->start();
    spdlog::info("wandrecd ready: camera {}, buttons {}, control socket {}", camera->describe(),
                 buttons->describe(), config.control_socket.string());
    notify->ready();
    notify->status(commands->status_line(commands->activity()));
    arm_tick();
    // A handler that throws is a bug, never the end of the daemon (an open
    // take would be lost): log it and go on serving.
    for (;;) {
      try {
        io.run();
        break;
      } catch (const std::exception& e) {
        ++handler_errors;
        spdlog::critical("internal error in an event handler: {} (continuing)", e.what());
      }
    }
    return exit_code;
  }
};

Daemon::Daemon(DaemonConfig config, DaemonOptions options)
    : impl_(std::make_unique<Impl>(std::move(config), options)) {}

// Impl's graph stops whatever run() did not (graph.hpp).
Daemon::~Daemon() = default;

int Daemon::run() {
  return impl_->run();
}

}  // namespace wandrec::daemon
