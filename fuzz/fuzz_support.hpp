#pragma once
// What every libFuzzer harness shares (fuzz/README.md). A reader may refuse its input only with
// mmm::Error of code data (exit 65), the way the tools report malformed files; anything else (another
// exception, another code, a crash, a leak, undefined behaviour) is a finding.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>

#include "core/bytes.hpp"
#include "core/crc32.hpp"
#include "core/error.hpp"

namespace mmm::fuzz {

// Runs `read` on one input: returns when it succeeds or refuses the input as malformed, aborts (a
// finding libFuzzer reports with the input) otherwise.
template <class F>
void expectDataErrorOnly(F&& read) {
  try {
    read();
  } catch (const mmm::Error& e) {
    if (e.code() == ExitCode::data) return;
    std::fprintf(stderr, "reader threw mmm::Error with exit code %d, not 65: %s\n", int(e.code()), e.what());
    std::abort();
  }
  // Any other exception escapes: libFuzzer reports it (std::terminate, then abort).
}

// A copy of `data` with the container header's and every chunk's CRC32 recomputed wherever the
// framing is intact, so that mutations reach the record decoders behind the CRC check instead of
// stopping at it. Walks containers back to back as parseStream does; leaves the rest untouched.
inline Bytes withValidCrcs(const std::uint8_t* data, std::size_t size) {
  Bytes b(data, data + size);
  auto get32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;  // little-endian machines only (as the format's own reader)
  };
  auto put32 = [&](std::size_t at, std::uint32_t v) { std::memcpy(b.data() + at, &v, 4); };
  std::size_t pos = 0;
  while (pos + 20 <= b.size()) {
    put32(pos + 16, crc32(ByteSpan(b.data() + pos, 16)));
    std::size_t at = pos + 20;
    bool end = false;
    while (!end && at + 12 <= b.size()) {
      const std::uint64_t length = get32(at);
      if (at + 12 + length > b.size()) return b;
      const ByteSpan type(b.data() + at + 4, 4);
      put32(at + 8 + length, crc32(ByteSpan(b.data() + at + 8, length), crc32(type)));
      end = std::memcmp(type.data(), "MEND", 4) == 0;
      at += 12 + length;
    }
    if (!end) return b;
    pos = at;
  }
  return b;
}

}  // namespace mmm::fuzz
