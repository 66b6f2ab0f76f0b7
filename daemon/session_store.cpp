#include "daemon/session_store.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <random>
#include <sstream>

#include "common/atomic_file.hpp"

namespace wandrec::daemon {
namespace fs = std::filesystem;

std::string utc_now_iso() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

SessionStore::SessionStore(fs::path spool_dir) : root_(std::move(spool_dir) / "sessions") {
  fs::create_directories(root_);
}

std::string SessionStore::create(const nlohmann::json& initial) {
  std::lock_guard lock(mu_);
  static thread_local std::mt19937 rng{std::random_device{}()};
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  for (int attempt = 0; attempt < 100; ++attempt) {
    char id[96];
    std::snprintf(id, sizeof id, "%04d%02d%02d-%02d%02d%02d-%04x", tm.tm_year + 1900, tm.tm_mon + 1,
                  tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                  static_cast<unsigned>(rng() & 0xFFFFu));
    std::error_code ec;
    if (!fs::create_directory(root_ / id, ec)) {
      if (ec) throw std::runtime_error((root_ / id).string() + ": " + ec.message());
      continue;  // exists: draw again
    }
    nlohmann::json j = initial;
    j["id"] = id;
    if (!j.contains("status")) j["status"] = "recording";
    write_file_atomic(root_ / id / "session.json", j.dump(2) + "\n");
    fsync_directory(root_);
    return id;
  }
  throw std::runtime_error(root_.string() + ": cannot find a free session id");
}

std::optional<nlohmann::json> SessionStore::read(const std::string& id) const {
  std::ifstream in(root_ / id / "session.json");
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

nlohmann::json SessionStore::update(const std::string& id, const nlohmann::json& patch) {
  std::lock_guard lock(mu_);
  nlohmann::json j = read(id).value_or(nlohmann::json::object());
  j["id"] = id;
  for (auto it = patch.begin(); it != patch.end(); ++it) j[it.key()] = it.value();
  write_file_atomic(root_ / id / "session.json", j.dump(2) + "\n");
  return j;
}

std::vector<SessionInfo> SessionStore::list() const {
  std::lock_guard lock(mu_);
  std::vector<SessionInfo> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root_, ec)) {
    if (!e.is_directory()) continue;
    const std::string id = e.path().filename().string();
    auto j = read(id);
    if (!j) {
      if (!fs::exists(e.path() / "journal.wjl")) continue;
      j = nlohmann::json{{"id", id}, {"status", "recording"}};
    }
    SessionInfo s;
    s.id = id;
    s.status = j->value("status", "unknown");
    s.json = std::move(*j);
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(),
            [](const SessionInfo& a, const SessionInfo& b) { return a.id < b.id; });
  return out;
}

}  // namespace wandrec::daemon
