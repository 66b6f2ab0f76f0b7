#pragma once
// Daemon: wandrecd assembled. Owns, in construction order, the recorder's
// io_context, the session store, the outbox and uploader, the processing
// worker, the recorder, the tracker stage, the frame and button sources,
// the control socket and the systemd notifier (docs/architecture.md,
// threading model).
//
// run() recovers unfinished sessions (status recording/recorded/processing:
// their journals are processed up to the last good record), starts
// everything, signals READY and runs the io_context until SIGTERM/SIGINT
// (or, with `once`, until the sources ended and every take is processed
// and uploaded). Shutdown in two phases: stop the sources (their threads
// joined), let the posted poses and events drain, end an open take
// (journal closed with fsync, status "recorded", processed at the next
// start unless the worker gets to it first), then stop the control socket,
// the uploader and the worker.
#include <memory>

#include "daemon/config.hpp"

namespace wandrec::daemon {

struct DaemonOptions {
  bool once = false;  // exit when the input ended and all work is done
};

class Daemon {
 public:
  // Loads the cube and camera files, opens the sources and the spool; throws
  // (ConfigError, ReplayError, std::runtime_error) naming the bad input.
  Daemon(DaemonConfig config, DaemonOptions options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Returns the process exit code: 0, or 1 when (in once mode) a session
  // failed to process or upload.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wandrec::daemon
