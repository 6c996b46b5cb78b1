#pragma once
#include <cstdint>

#include "core/bytes.hpp"

namespace mmm {
// CRC-32 (ISO-HDLC, the one PNG and zlib use), continued from `crc`.
std::uint32_t crc32(ByteSpan data, std::uint32_t crc = 0);
}  // namespace mmm
