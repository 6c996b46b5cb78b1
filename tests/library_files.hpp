#pragma once
// A test helper for library files: written, then read back, must be refused naming the file.
#include <gtest/gtest.h>

#include <string>

#include "core/error.hpp"
#include "formats/container.hpp"
#include "formats/records.hpp"

namespace mmm::test {

// `f` written and read back as "bad.mmm" is refused with a DataError naming the file and `what`.
inline void expectRefused(const formats::LibraryFile& f, const std::string& what) {
  const Bytes b = formats::writeLibraryFile(f);
  try {
    formats::readLibraryFile(formats::parseContainer(b, "bad.mmm"), "bad.mmm");
    ADD_FAILURE() << "accepted: " << what;
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.mmm"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

}  // namespace mmm::test
