// SPDX-License-Identifier: MIT
#pragma once
// CRC-32 (IEEE 802.3, the zlib/PNG polynomial) for the per-record checksums
// of the session journal. Pure function, thread-safe.
#include <cstdint>
#include <string_view>

namespace wandrec::daemon {

std::uint32_t crc32(std::string_view bytes);

}  // namespace wandrec::daemon
