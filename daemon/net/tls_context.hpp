// SPDX-License-Identifier: MIT
#pragma once
// asio::ssl contexts for the upload link (private to wandrec_net): TLS 1.3
// only, peer certificates required and checked against the CA file.
#include <asio/ssl.hpp>
#include <string>

#include "daemon/net/tls.hpp"

namespace wandrec::net {

// Throw std::runtime_error naming the file that cannot be loaded.
asio::ssl::context make_server_context(const TlsSettings& tls);
asio::ssl::context make_client_context(const TlsSettings& tls);

// Makes `ssl` (a client connection) check that the server's certificate is
// for `host` (a DNS name or an IP address) and sends `host` as SNI.
void expect_server_name(SSL* ssl, const std::string& host);

// The first CN of the peer certificate's subject; "" when there is none.
std::string peer_common_name(SSL* ssl);

// OpenSSL's queued errors as one line ("" when none), clearing the queue.
std::string openssl_errors();

}  // namespace wandrec::net
