// SPDX-License-Identifier: MIT
#pragma once
// TLS settings of the upload link (docs/protocol.md, "Security"): mutual
// TLS 1.3 against one private CA. The receiver presents its certificate and
// accepts only clients whose certificate that CA signed; the uploader checks
// the receiver's certificate against the same CA and the host name (or IP
// address) it connects to. `insecure_plaintext` turns TLS off; it is refused
// unless the address is a loopback address.
#include <filesystem>
#include <optional>
#include <string>

namespace wandrec::net {

struct TlsSettings {
  std::filesystem::path ca_file;    // PEM: the CA that signed the other side
  std::filesystem::path cert_file;  // PEM: this side's certificate
  std::filesystem::path key_file;   // PEM: this side's private key
  bool insecure_plaintext = false;  // no TLS at all (loopback only)
};

// Whether `host` is a loopback IP address (127.0.0.0/8, ::1) or "localhost".
bool is_loopback_host(const std::string& host);

// Why `tls` cannot be used for a link to or on `host`, or std::nullopt:
// plaintext on a non-loopback address, or a missing file name.
std::optional<std::string> check_tls_settings(const TlsSettings& tls, const std::string& host);

// The files of a client's `tls` checked without connecting (what
// `wandrecd --check-config` runs): each one readable PEM, the private key
// the certificate's, the certificate signed by the CA, for client use
// (clientAuth) and valid now, the CA valid now. Throws std::runtime_error
// whose message starts with the configuration key of the file at fault,
// `key_prefix` + "ca_file" / "cert_file" / "key_file" (e.g.
// "server.cert_file: /etc/wandrec/pki/wand.crt: expired on ...").
void check_client_tls_files(const TlsSettings& tls, const std::string& key_prefix);

}  // namespace wandrec::net
