#pragma once
// A test helper for library files: written, then read back, must be refused naming the file.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "core/error.hpp"
#include "formats/container.hpp"
#include "formats/records.hpp"

namespace mmm::test {

// The bytes `b`, read as the library "bad.mmm", are refused with a DataError naming the file and `what`.
inline void expectReadRefused(const Bytes& b, const std::string& what) {
  try {
    formats::readLibraryFile(formats::parseContainer(b, "bad.mmm"), "bad.mmm");
    ADD_FAILURE() << "accepted: " << what;
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.mmm"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

// `f` written and read back is refused so.
inline void expectRefused(const formats::LibraryFile& f, const std::string& what) { expectReadRefused(formats::writeLibraryFile(f), what); }

// `good` written, then its first frontier record's bytes from `at` (within the record: 12 the centre,
// 36 the normal) replaced by `patch`, past the writer's own checks: refused as expectRefused says.
inline void expectRefusedPatched(const formats::LibraryFile& good, std::size_t at, const Bytes& patch, const std::string& what) {
  const Bytes b = formats::writeLibraryFile(good);
  const auto c = formats::parseContainer(b, "good.mmm");
  formats::ContainerWriter w(c.kind, c.minor);
  for (const auto& chunk : c.chunks) {
    Bytes payload(chunk.payload.begin(), chunk.payload.end());
    if (chunk.type == formats::kFrontierChunk) std::memcpy(payload.data() + 4 + at, patch.data(), patch.size());
    w.add(chunk.type, payload);
  }
  expectReadRefused(w.finish(), what);
}

}  // namespace mmm::test
