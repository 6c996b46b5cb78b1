#include "core/crc32.hpp"

#include <zlib.h>

namespace mmm {
std::uint32_t crc32(ByteSpan data, std::uint32_t crc) {
  // zlib takes uInt lengths: feed large buffers in pieces.
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  uLong c = crc;
  while (n > 0) {
    const uInt piece = n > (1u << 30) ? (1u << 30) : static_cast<uInt>(n);
    c = ::crc32(c, p, piece);
    p += piece;
    n -= piece;
  }
  return static_cast<std::uint32_t>(c);
}
}  // namespace mmm
