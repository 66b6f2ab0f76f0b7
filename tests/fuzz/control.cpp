// SPDX-License-Identifier: MIT
// Fuzz target: the control socket's request parser (ControlServer::answer
// of daemon/control_server.hpp), fed what a local client may send as one
// request line. The handler stands in for the daemon's commands: it reads
// "cmd" the careless way (.at().get<std::string>(), which throws on a
// missing or non-string field) and echoes raw request bytes back, so the
// parser's and the reply's error paths are both reached. For any line the
// reply is one line of valid JSON, an object with a boolean "ok" and, when
// false, a string "error"; a line that is not JSON gets "bad request: not
// JSON: ..." without the parser's quote of the bytes it read.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "daemon/control_server.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using wandrec::daemon::ControlServer;
using wandrec::daemon::ControlStats;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);
  const ControlServer::Handler handler = [&line](const nlohmann::json& request) {
    const std::string cmd = request.at("cmd").get<std::string>();
    if (cmd == "echo") return nlohmann::json{{"ok", true}, {"raw", line}};
    if (cmd == "status") return nlohmann::json{{"ok", true}, {"state", "idle"}};
    return nlohmann::json{{"ok", false}, {"error", "unknown command \"" + cmd + "\""}};
  };
  ControlStats stats;
  const std::string reply = ControlServer::answer(handler, line, stats);
  FUZZ_CHECK(!reply.empty() && reply.find('\n') == std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(reply);  // throws (a finding) if not JSON
  FUZZ_CHECK(j.is_object() && j.contains("ok") && j["ok"].is_boolean());
  if (!j["ok"].get<bool>()) {
    FUZZ_CHECK(j.contains("error") && j["error"].is_string());
  }
  if (!nlohmann::json::accept(line)) {
    FUZZ_CHECK(!j["ok"].get<bool>());
    const std::string error = j["error"].get<std::string>();
    FUZZ_CHECK(error.rfind("bad request: not JSON: ", 0) == 0);
    FUZZ_CHECK(error.find("last read") == std::string::npos);
  }
  return 0;
}
