// SPDX-License-Identifier: MIT
#pragma once
// Client side of the control socket (used by `wandrec status|start|stop|
// sessions`): sends one JSON request line, returns the reply object.
// Throws std::runtime_error naming the socket when it cannot connect
// (absent, permission denied) or the reply is not JSON. Blocking, with a
// timeout; thread-safe (no state).
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace wandrec::daemon {

inline constexpr const char* kDefaultControlSocket = "/run/wandrec/control.sock";

nlohmann::json control_request(const std::filesystem::path& socket, const nlohmann::json& request,
                               std::chrono::milliseconds timeout = std::chrono::seconds(5));

}  // namespace wandrec::daemon
