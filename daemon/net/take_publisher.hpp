// SPDX-License-Identifier: MIT
#pragma once
// TakePublisher: fans the receiver's stored takes out to an MQTT broker.
// Every file of DIR/<client>/<session>/ is published retained at QoS 1 on
// `<prefix>/<client>/<session>/<file>` (its bytes), and once the session has
// had no new file for `settle`, a JSON summary retained at QoS 1 on
// `<prefix>/<client>/<session>`:
//
//   {"client": "wand-07", "session": "20261212-...", "name": "take",
//    "duration": 2.9, "keyframes": 12,
//    "files": [{"name": "take.mrs", "size": 1234, "sha256": "<hex>",
//               "topic": "wandrec/takes/wand-07/20261212-.../take.mrs"}, ...]}
//
// (name, duration and keyframes as `describe` finds them in the take's
// files; null when it finds none). Files come before their summary, so a
// client that sees a summary finds every file it lists retained already.
// A file arriving after the summary (an upload that resumed later) is
// published and the summary published again, listing it.
//
// Nothing is lost: the store is the list of what must be published, and
// DIR/.mqtt/<host>_<port>.published (one line "<sha256> <topic>" appended
// and fdatasync'ed after each acknowledgement of the broker) what was. On
// construction every stored file and summary whose topic is not there with
// the same hash is pending, so takes stored while the broker was down or the
// receiver was stopped are published once the broker is back; ones already
// acknowledged are not sent again. (A crash between the broker's
// acknowledgement and the line reaching the disk sends that one message
// again on the next start: QoS 1 is at least once.)
//
// Threading: one thread of its own publishes (blocking on the broker's
// acknowledgements); stored() may be called from any thread and returns at
// once. The destructor stops the thread; what was not acknowledged stays
// pending on disk.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "daemon/net/mqtt_publisher.hpp"

namespace wandrec::net {

// What a take's file tells about the take, for the summary.
struct TakeFacts {
  std::string name;
  double duration = 0;  // seconds
  std::size_t keyframes = 0;
};
// Facts from one stored file, or nullopt when the file has none (the
// receiver's `describe` reads .mrs scripts).
using DescribeFn =
    std::function<std::optional<TakeFacts>(const std::string& name, std::string_view content)>;

struct TakePublisherConfig {
  std::filesystem::path dir;  // the receiver's store
  MqttOptions mqtt;
  std::string prefix = "wandrec/takes";
  std::chrono::milliseconds settle{2000};  // quiet time before a session's summary
  std::chrono::milliseconds retry{1000};   // wait after a failed publish
  DescribeFn describe;
};

class TakePublisher {
 public:
  // Reads the published list and scans DIR for what is pending; throws
  // std::runtime_error naming the path when DIR/.mqtt/ cannot be made or
  // read, MqttError for a client libmosquitto refuses.
  explicit TakePublisher(TakePublisherConfig config);
  ~TakePublisher();
  TakePublisher(const TakePublisher&) = delete;
  TakePublisher& operator=(const TakePublisher&) = delete;

  // A file of the store was stored (or found stored): publish it, then the
  // session's summary `settle` after its last file.
  void stored(const std::string& client, const std::string& session, const std::string& name);

  struct Stats {
    std::uint64_t published = 0;  // messages the broker acknowledged (files and summaries)
    std::uint64_t takes = 0;      // summaries among them
    std::uint64_t pending = 0;    // sessions with something not yet acknowledged
    std::uint64_t failures = 0;   // publish attempts that failed (broker down, timeout)
    bool connected = false;
  };
  Stats stats() const;  // thread-safe

  // The summary's topic and JSON for a session as stored now (for tests
  // and the tools).
  static std::string summary_topic(const std::string& prefix, const std::string& client,
                                   const std::string& session);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace wandrec::net
