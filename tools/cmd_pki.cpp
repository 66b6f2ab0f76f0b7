// SPDX-License-Identifier: MIT
// `wandrec pki`: the private PKI of the upload link (docs/protocol.md,
// "Security"). `init DIR` makes the CA and the receiver's key and
// certificate; `enroll DIR NAME` makes a wand's key and certificate, with a
// copy of the CA certificate, in DIR/wands/NAME/ (the files the wand's
// /etc/wandrec/pki/ needs).
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "daemon/net/pki.hpp"
#include "tools/command.hpp"

namespace wandrec::tools {
namespace {

struct PkiOptions {
  std::string dir;
  std::string name;
  std::vector<std::string> hosts;
  int days = 3650;
};

template <class F>
void guarded(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    throw CommandError(e.what(), 2);
  } catch (const std::runtime_error& e) {
    throw CommandError(e.what());
  }
}

void run_init(const PkiOptions& o) {
  net::pki::InitOptions init;
  if (!o.hosts.empty()) init.receiver_hosts = o.hosts;
  init.days = o.days;
  guarded([&] { net::pki::init(o.dir, init); });
  std::string names;
  for (const auto& h : init.receiver_hosts) names += (names.empty() ? "" : ", ") + h;
  std::cout << "pki: CA " << o.dir << "/ca.crt (key ca.key: keep it offline)\n"
            << "pki: receiver " << o.dir << "/receiver.crt for " << names << "\n"
            << "pki: next: wandrec pki enroll " << o.dir << " NAME, for each wand\n";
}

void run_enroll(const PkiOptions& o) {
  std::filesystem::path out;
  guarded([&] { out = net::pki::enroll(o.dir, o.name, o.days); });
  std::cout << "pki: wand " << o.name << ": " << out.string()
            << "/{wand.key,wand.crt,ca.crt}; copy them to the wand's /etc/wandrec/pki/\n";
}

const bool registered = register_command("pki", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "pki", "make the CA, the receiver's and the wands' TLS keys and certificates");
  sub->require_subcommand(1);
  auto o = std::make_shared<PkiOptions>();

  auto* init = sub->add_subcommand(
      "init", "make DIR/ca.{key,crt} and DIR/receiver.{key,crt} (never overwrites)");
  init->add_option("DIR", o->dir, "PKI directory (created if missing)")->required();
  init->add_option("--host", o->hosts,
                   "a host name or IP address the wands dial to reach the receiver (repeatable; "
                   "default localhost, 127.0.0.1, ::1)");
  init->add_option("--days", o->days, "validity in days")
      ->capture_default_str()
      ->check(CLI::Range(1, 36500));
  init->callback([o] { run_init(*o); });

  auto* enroll = sub->add_subcommand(
      "enroll", "make DIR/wands/NAME/{wand.key,wand.crt,ca.crt} for the wand NAME");
  enroll->add_option("DIR", o->dir, "PKI directory of `wandrec pki init`")->required();
  enroll
      ->add_option("NAME", o->name,
                   "the wand's name (its directory on the receiver): 1-64 of A-Z a-z 0-9 . _ -")
      ->required();
  enroll->add_option("--days", o->days, "validity in days")
      ->capture_default_str()
      ->check(CLI::Range(1, 36500));
  enroll->callback([o] { run_enroll(*o); });
});

}  // namespace
}  // namespace wandrec::tools
