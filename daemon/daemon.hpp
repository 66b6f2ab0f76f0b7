// SPDX-License-Identifier: MIT
#pragma once
// Daemon: wandrecd assembled. Construction opens, in this order, the frame
// and button sources (bad replay files fail before the spool is touched),
// the cube tracker, the spool lock (a second daemon on the same spool
// fails here), the session store, the outbox, the recorder, then the
// stage graph (daemon/graph/graph.hpp: uploader, processing worker,
// recorder inbox, tracker, latest-frame slot, luma converter, buttons,
// camera), the control socket, the systemd notifier and the status LED
// (docs/architecture.md, threading model).
//
// run() recovers unfinished sessions (status recording/recorded/processing:
// their journals are processed up to the last good record), starts
// everything, signals READY and runs the io_context until SIGTERM/SIGINT
// (or, with `once`, until the sources ended and every take is processed
// and uploaded). One way down: the graph stops its nodes in order (sources
// first, their threads joined, then converter, slot and tracker, the inbox,
// the worker after its running take, the uploader); the poses already
// posted drain, then an open take is ended (journal closed with fsync,
// status "recorded", processed at the next start) and the control socket
// closes. Destroying a Daemon that did not run stops the graph the same way.
#include <memory>

#include "daemon/config.hpp"

namespace wandrec::daemon {

struct DaemonOptions {
  bool once = false;  // exit when the input ended and all work is done
};

class Daemon {
 public:
  // Loads the cube and camera files, opens the sources and the spool; throws
  // (InputError, std::runtime_error) naming the bad input.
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
