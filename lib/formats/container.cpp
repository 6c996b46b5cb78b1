#include "formats/container.hpp"

#include <algorithm>
#include <cstring>

#include "core/crc32.hpp"
#include "core/error.hpp"
#include "core/file_io.hpp"

namespace mmm::formats {
namespace {
constexpr ChunkType kEnd = chunkType("MEND");

bool printableType(const ChunkType& t) {
  return std::all_of(t.begin(), t.end(), [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); });
}
}  // namespace

const char* kindName(Kind k) {
  switch (k) {
    case Kind::polytope: return "polytope";
    case Kind::library: return "library";
    case Kind::mission: return "mission";
    case Kind::route: return "route";
    case Kind::packet: return "packet";
  }
  return "unknown";
}

bool hasMagic(ByteSpan data, std::size_t pos) {
  return data.size() >= pos + kMagic.size() && std::equal(kMagic.begin(), kMagic.end(), data.begin() + pos);
}

Container parseContainer(ByteSpan data, const std::string& file, std::size_t pos) {
  if (pos >= data.size()) throw DataError(file, pos, "empty input: expected an mmm file");
  ByteReader r(data.subspan(pos), file, pos);
  if (!hasMagic(data, pos)) {
    // Name the first byte that differs, so a text file or another format is recognisable.
    std::size_t i = 0;
    while (pos + i < data.size() && i < kMagic.size() && data[pos + i] == kMagic[i]) ++i;
    if (pos + i >= data.size()) throw DataError(file, pos + i, "truncated: file ends inside the mmm magic");
    throw DataError(file, pos + i, "not an mmm file (bad magic)");
  }
  if (r.remaining() < kHeaderSize) throw DataError(file, data.size(), "truncated: file ends inside the 20-byte header");
  r.take(kMagic.size(), "magic");
  Container c;
  c.offset = pos;
  c.major = r.get<std::uint16_t>("major version");
  c.minor = r.get<std::uint16_t>("minor version");
  const auto kind = r.get<std::uint16_t>("kind");
  const auto flags = r.get<std::uint16_t>("flags");
  const auto header_crc = r.get<std::uint32_t>("header CRC");
  if (crc32(data.subspan(pos, 16)) != header_crc) throw DataError(file, pos + 16, "header CRC mismatch");
  if (c.major != kMajor)
    throw DataError(file, pos + 8, "format version " + std::to_string(c.major) + "." + std::to_string(c.minor) +
                                       " is not supported (this reader reads " + std::to_string(kMajor) + ".x)");
  if (kind < 1 || kind > 5) throw DataError(file, pos + 12, "unknown kind " + std::to_string(kind));
  if (flags != 0) throw DataError(file, pos + 14, "reserved flags are not zero");
  c.kind = static_cast<Kind>(kind);

  for (;;) {
    const std::uint64_t chunk_at = r.offset();
    if (r.remaining() == 0) throw DataError(file, chunk_at, "truncated: file ends before the MEND chunk");
    if (r.remaining() < kChunkOverhead)
      throw DataError(file, chunk_at, "truncated: file ends inside a chunk header");
    const auto length = r.get<std::uint32_t>("chunk length");
    ChunkType type;
    const ByteSpan type_bytes = r.take(4, "chunk type");
    std::memcpy(type.data(), type_bytes.data(), 4);
    if (length > kMaxChunkPayload)
      throw DataError(file, chunk_at, "chunk length " + std::to_string(length) + " exceeds the limit of " +
                                          std::to_string(kMaxChunkPayload) + " bytes");
    if (static_cast<std::uint64_t>(length) + 4 > r.remaining())
      throw DataError(file, chunk_at, "truncated: chunk '" + (printableType(type) ? typeName(type) : "?") +
                                          "' declares " + std::to_string(length) + " bytes, " +
                                          std::to_string(r.remaining() >= 4 ? r.remaining() - 4 : 0) + " present");
    const std::uint64_t payload_at = r.offset();
    const ByteSpan payload = r.take(length, "chunk payload");
    const auto stored_crc = r.get<std::uint32_t>("chunk CRC");
    const std::uint32_t crc = crc32(payload, crc32(type_bytes));
    if (crc != stored_crc) throw DataError(file, payload_at + length, "CRC mismatch in chunk at byte " +
                                                                          std::to_string(chunk_at));
    if (!printableType(type)) throw DataError(file, chunk_at + 4, "chunk type is not four ASCII letters");
    if (type == kEnd) {
      if (length != 0) throw DataError(file, chunk_at, "MEND chunk must be empty");
      c.size = r.offset() - pos;
      return c;
    }
    c.chunks.push_back(Chunk{type, chunk_at, payload_at, payload});
  }
}

std::vector<Container> parseStream(ByteSpan data, const std::string& file) {
  std::vector<Container> out;
  std::size_t pos = 0;
  do {
    out.push_back(parseContainer(data, file, pos));
    pos += out.back().size;
  } while (pos < data.size());
  return out;
}

ContainerWriter::ContainerWriter(Kind kind, std::uint16_t minor) {
  out_.reserve(256);  // also spares GCC 12 a false -Wstringop-overflow on inserting into an empty vector
  ByteWriter w(out_);
  w.bytes(kMagic);
  w.put<std::uint16_t>(kMajor);
  w.put<std::uint16_t>(minor);
  w.put<std::uint16_t>(static_cast<std::uint16_t>(kind));
  w.put<std::uint16_t>(0);
  w.put<std::uint32_t>(crc32(ByteSpan(out_.data(), 16)));
}

void ContainerWriter::add(const ChunkType& type, ByteSpan payload) {
  if (payload.size() > kMaxChunkPayload)
    throw Error(ExitCode::software, "chunk '" + typeName(type) + "' is larger than the format allows");
  ByteWriter w(out_);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(payload.size()));
  const auto* t = reinterpret_cast<const std::uint8_t*>(type.data());
  w.bytes(ByteSpan(t, 4));
  w.bytes(payload);
  w.put<std::uint32_t>(crc32(payload, crc32(ByteSpan(t, 4))));
}

Bytes ContainerWriter::finish() {
  add(kEnd, {});
  return std::move(out_);
}

Container loadSingleContainer(const std::string& path, Bytes& bytes, const std::string& what) {
  const std::string name = path == "-" ? "<stdin>" : path;
  bytes = readInput(path);
  Container c = parseContainer(bytes, name);
  if (c.offset + c.size != bytes.size()) {
    std::string message = "a ";  // (built up: GCC 12 sees a false -Wrestrict in "a " + what)
    message += what;
    message += " file holds one container; more bytes follow it";
    throw DataError(name, c.size, message);
  }
  return c;
}

}  // namespace mmm::formats
