// SPDX-License-Identifier: MIT
#pragma once
// What wandrecd answers on its control socket (docs/daemon.md, "Control
// socket"): status, start, stop, sessions. Also the state summary the
// systemd status line and the LED are drawn from. Reads the running
// daemon's parts through references.
//
// Threads: the io thread only (the recorder's; ControlServer calls handle()
// there).
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

#include "daemon/take_machine.hpp"
#include "daemon/take_record.hpp"

namespace wandrec::drivers {
class FrameSource;
}

namespace wandrec::net {
class Uploader;
class LivePublisher;
}  // namespace wandrec::net

namespace wandrec::daemon {

class OutboxView;
class Recorder;
class SessionStore;
class ProcessingWorker;
class WorkProgress;
class LumaConverter;
class LatestFrameSlot;
class TrackerSink;
class RecorderInbox;

struct DaemonParts {
  Recorder& recorder;
  SessionStore& store;
  ProcessingWorker& worker;
  OutboxView* outbox;       // null when uploads are disabled
  net::Uploader* uploader;  // null when uploads are disabled
  const WorkProgress& progress;
  const LumaConverter& converter;
  const LatestFrameSlot& slot;
  const TrackerSink& tracker;
  const RecorderInbox& inbox;
  std::string camera;  // the sources' describe()
  std::string buttons;
  const net::LivePublisher* live = nullptr;             // null without [mqtt]
  const drivers::FrameSource* camera_source = nullptr;  // its driver's drops; may be null
};

// The frame counters since start (status "camera", a take's "frames"):
// frames (counted as they leave the hand-off: tracked, overwritten or
// unconvertible), tracked, late, dropped = overwritten in the slot before the
// tracker took them + lost by the camera driver (sequence gaps).
FrameCounts frame_counts(const LumaConverter& converter, const LatestFrameSlot& slot,
                         const TrackerSink& tracker, const drivers::FrameSource* source);

// What the recorder is doing, from one look at the worker queue and the
// outbox (a directory scan).
struct Activity {
  RecorderState state = RecorderState::Idle;
  std::size_t processing = 0;  // takes queued or being processed
  std::size_t uploads = 0;     // files waiting in the outbox
};

class ControlCommands {
 public:
  explicit ControlCommands(DaemonParts parts) : d_(std::move(parts)) {}

  Activity activity() const;
  // "recording session <id>, <n> samples, <k> to process, <m> files to upload"
  std::string status_line(const Activity& a) const;
  nlohmann::json status() const;
  nlohmann::json sessions() const;
  // One request -> its reply ({"ok": false, "error": ...} for a bad one).
  nlohmann::json handle(const nlohmann::json& request);

 private:
  nlohmann::json start();
  nlohmann::json stop();
  nlohmann::json camera_json() const;

  DaemonParts d_;
};

}  // namespace wandrec::daemon
