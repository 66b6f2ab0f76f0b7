// SPDX-License-Identifier: MIT
#include "daemon/control_commands.hpp"

#include "daemon/graph/latest_frame_slot.hpp"
#include "daemon/graph/luma_converter.hpp"
#include "daemon/graph/recorder_inbox.hpp"
#include "daemon/graph/tracker_sink.hpp"
#include "daemon/net/live_publisher.hpp"
#include "daemon/net/uploader.hpp"
#include "daemon/outbox_view.hpp"
#include "daemon/processing_worker.hpp"
#include "daemon/recorder.hpp"
#include "daemon/session_store.hpp"
#include "daemon/work_progress.hpp"
#include "drivers/frame.hpp"

namespace wandrec::daemon {

Activity ControlCommands::activity() const {
  const std::size_t p = d_.worker.busy();
  const std::size_t u = d_.outbox ? d_.outbox->pending_count() : 0;
  return {recorder_state(d_.recorder.take_open(), p, u), p, u};
}

std::string ControlCommands::status_line(const Activity& a) const {
  std::string line = to_string(a.state);
  if (d_.recorder.take_open()) {
    line += " session " + d_.recorder.session() + ", " + std::to_string(d_.recorder.samples()) +
            " samples";
  }
  if (a.processing) line += ", " + std::to_string(a.processing) + " to process";
  if (a.uploads) line += ", " + std::to_string(a.uploads) + " files to upload";
  return line;
}

FrameCounts frame_counts(const LumaConverter& converter, const LatestFrameSlot& slot,
                         const TrackerSink& tracker, const drivers::FrameSource* source) {
  // A frame counts once it left the hand-off: tracked (with a pose or not),
  // overwritten, or unconvertible. Counted as it comes in, the one or two
  // frames in flight when a take starts would be tracked within the take
  // without having come in within it.
  const TrackerStats t = tracker.stats();
  FrameCounts f;
  f.frames = t.frames + slot.skipped() + converter.stats().bad_frames;
  f.tracked = t.tracked;
  f.late = t.late;
  f.dropped = slot.skipped() + (source != nullptr ? source->stats().dropped : 0);
  return f;
}

nlohmann::json ControlCommands::camera_json() const {
  const ConverterStats c = d_.converter.stats();
  const TrackerStats t = d_.tracker.stats();
  const FrameCounts f = frame_counts(d_.converter, d_.slot, d_.tracker, d_.camera_source);
  return {{"source", d_.camera},
          {"frames", c.frames},
          {"tracked", t.tracked},
          {"skipped", d_.slot.skipped()},
          {"late", f.late},
          {"dropped", f.dropped},
          {"bad_frames", c.bad_frames + t.bad_frames},
          {"ended", d_.inbox.frames_ended()}};
}

nlohmann::json ControlCommands::status() const {
  const Activity a = activity();
  const bool open = d_.recorder.take_open();
  nlohmann::json s;
  s["ok"] = true;
  s["state"] = to_string(a.state);
  s["session"] = open ? d_.recorder.session() : "";
  s["samples"] = open ? d_.recorder.samples() : 0;
  s["processing_queue"] = a.processing;
  s["pending_uploads"] = a.uploads;
  const WorkProgress::Lines p = d_.progress.lines();
  s["progress"] = {{"processing", p.processing}, {"upload", p.upload}};
  if (d_.uploader) {
    const auto u = d_.uploader->status();
    s["uploader"] = {{"connected", u.connected}, {"acked", u.acked},
                     {"failed", u.failed},       {"corrupt", u.corrupt},
                     {"attempt", u.attempt},     {"last_error", u.last_error}};
  }
  if (d_.outbox) {
    const OutboxHealth h = d_.outbox->health();
    s["outbox"] = {{"errors", h.errors}, {"last_error", h.last_error}};
  }
  if (d_.live) {
    const auto l = d_.live->stats();
    s["live"] = {{"connected", l.connected},
                 {"offered", l.offered},
                 {"sent", l.sent},
                 {"dropped", l.dropped}};
  }
  s["camera"] = camera_json();
  s["buttons"] = {{"source", d_.buttons}, {"ended", d_.inbox.events_ended()}};
  s["error"] = d_.recorder.error();
  return s;
}

nlohmann::json ControlCommands::sessions() const {
  nlohmann::json list = nlohmann::json::array();
  for (const TakeRecord& r : d_.store.list()) {
    const nlohmann::json j = to_json(r);
    nlohmann::json e{{"id", r.id}, {"status", j["status"]}};
    for (const char* k : {"created_utc", "samples", "keyframes", "files", "error", "metrics"}) {
      if (j.contains(k)) e[k] = j[k];
    }
    list.push_back(e);
  }
  return {{"ok", true}, {"sessions", list}};
}

nlohmann::json ControlCommands::start() {
  if (d_.recorder.take_open()) {
    return {{"ok", false}, {"error", "already recording session " + d_.recorder.session()}};
  }
  const std::string id = d_.recorder.start_now();
  if (id.empty()) return {{"ok", false}, {"error", "cannot start: " + d_.recorder.error()}};
  return {{"ok", true}, {"session", id}};
}

nlohmann::json ControlCommands::stop() {
  if (!d_.recorder.take_open()) return {{"ok", false}, {"error", "not recording"}};
  return {{"ok", true}, {"session", d_.recorder.stop_now("control")}};
}

nlohmann::json ControlCommands::handle(const nlohmann::json& req) {
  const std::string cmd = req.is_object() && req.contains("cmd") && req["cmd"].is_string()
                              ? req["cmd"].get<std::string>()
                              : "";
  if (cmd == "status") return status();
  if (cmd == "start") return start();
  if (cmd == "stop") return stop();
  if (cmd == "sessions") return sessions();
  return {{"ok", false},
          {"error", "unknown command \"" + cmd + "\" (known: status, start, stop, sessions)"}};
}

}  // namespace wandrec::daemon
