#pragma once
// The mmm container (formats/SPEC.md): a 20-byte header (PNG-style magic, major/minor version,
// kind, flags, header CRC) followed by chunks (length, type, payload, CRC32 of type+payload) and an
// `MEND` chunk. Little-endian always. This layer knows bytes and framing, not algorithms.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/bytes.hpp"

namespace mmm::formats {

inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'M', 'M', '\r', '\n', 0x1a, '\n'};
inline constexpr std::uint16_t kMajor = 1;
inline constexpr std::uint16_t kMinor = 6;  // 1.1 added FRNT; 1.2 CLST, FCID, VIEW, SVPT; 1.3 packets (PHDR, VBAS, ZPOL); 1.4 ZPLY; 1.5 ZPVX; 1.6 ZPVC, VGRD
inline constexpr std::size_t kHeaderSize = 20;
inline constexpr std::size_t kChunkOverhead = 12;  // length + type + CRC
// No chunk may exceed this (also bounds what a reader allocates for one record).
inline constexpr std::uint32_t kMaxChunkPayload = 1u << 30;

enum class Kind : std::uint16_t { polytope = 1, library = 2, mission = 3, route = 4, packet = 5 };
const char* kindName(Kind k);

using ChunkType = std::array<char, 4>;
constexpr ChunkType chunkType(const char (&s)[5]) { return {s[0], s[1], s[2], s[3]}; }
inline std::string typeName(const ChunkType& t) { return std::string(t.begin(), t.end()); }

struct Chunk {
  ChunkType type{};
  std::uint64_t offset = 0;          // of the chunk's length field in the file
  std::uint64_t payload_offset = 0;  // of the payload's first byte
  ByteSpan payload;                  // view into the file bytes
};

struct Container {
  std::uint16_t major = kMajor;
  std::uint16_t minor = kMinor;
  Kind kind = Kind::polytope;
  std::uint64_t offset = 0;  // of the magic in the byte stream
  std::uint64_t size = 0;    // bytes from the magic to the end of MEND
  std::vector<Chunk> chunks; // every chunk but MEND, in file order
};

// True when `data` at `pos` starts with the mmm magic.
bool hasMagic(ByteSpan data, std::size_t pos = 0);

// Parses and checks one container starting at `pos` in `data` (named `file` in errors): magic,
// version (an unknown major is refused), kind, every length against the bytes present, every CRC,
// and the MEND chunk. Throws DataError with the byte offset of the first problem.
Container parseContainer(ByteSpan data, const std::string& file, std::size_t pos = 0);

// One or more containers back to back (a stream, as `mmm-star --poses -o -` writes).
std::vector<Container> parseStream(ByteSpan data, const std::string& file);

// Reads the file `path` ("-": stdin) into `bytes`, which must hold exactly one container (named
// `what` in the error when more bytes follow it); returns it parsed (its spans point into `bytes`).
Container loadSingleContainer(const std::string& path, Bytes& bytes, const std::string& what);

// Builds a container. Chunks are written in the order given.
class ContainerWriter {
 public:
  explicit ContainerWriter(Kind kind, std::uint16_t minor = kMinor);
  void add(const ChunkType& type, ByteSpan payload);
  // Appends MEND and returns the bytes; the writer is spent afterwards.
  Bytes finish();

 private:
  Bytes out_;
};

}  // namespace mmm::formats
