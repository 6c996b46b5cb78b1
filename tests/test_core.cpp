// Core layer: CRC, bounds-checked reading, number parsing, atomic output, input errors.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/crc32.hpp"
#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/parse.hpp"
#include "support.hpp"

namespace mmm {
namespace {

ByteSpan asBytes(const std::string& s) { return ByteSpan(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()); }

TEST(Crc32, MatchesTheStandardCheckValue) {
  // The CRC-32/ISO-HDLC check value of "123456789".
  EXPECT_EQ(crc32(asBytes("123456789")), 0xCBF43926u);
  EXPECT_EQ(crc32(asBytes("")), 0u);
  // Continuation equals one pass.
  EXPECT_EQ(crc32(asBytes("56789"), crc32(asBytes("1234"))), 0xCBF43926u);
}

TEST(ByteReader, RefusesToReadPastTheEnd) {
  const Bytes b = {1, 2, 3};
  ByteReader r(b, "f.mmm", 100);
  EXPECT_EQ(r.get<std::uint16_t>("x"), 0x0201);
  try {
    r.get<std::uint16_t>("y");
    FAIL() << "read past the end";
  } catch (const DataError& e) {
    EXPECT_EQ(e.offset(), 102u);
    EXPECT_NE(std::string(e.what()).find("f.mmm: byte 102"), std::string::npos) << e.what();
  }
}

TEST(ByteReader, DeclaredCountsAreCheckedBeforeAllocation) {
  const Bytes b(16, 0);
  ByteReader r(b, "f");
  EXPECT_NO_THROW(r.need(2, 8, "pairs"));
  EXPECT_THROW(r.need(3, 8, "pairs"), DataError);
  EXPECT_THROW(r.need(std::uint64_t(1) << 62, 8, "pairs"), DataError);  // no overflow in the product
}

TEST(ByteReader, NonFiniteNumbersAreRefused) {
  Bytes b;
  ByteWriter w(b);
  w.put(std::nan(""));
  w.put(INFINITY);
  ByteReader r(b, "f");
  EXPECT_THROW(r.getFinite<double>("a"), DataError);
  EXPECT_THROW(r.getFinite<float>("b"), DataError);
}

TEST(ParseNumbers, AcceptsListsAndRefusesGarbage) {
  EXPECT_EQ(parseNumbers("1,2.5,-3", ',', 3, 4, "--pose"), (std::vector<double>{1, 2.5, -3}));
  EXPECT_EQ(parseNumbers("100x50x3", 'x', 3, 3, "--size"), (std::vector<double>{100, 50, 3}));
  EXPECT_THROW(parseNumbers("1,2", ',', 3, 4, "--pose"), UsageError);
  EXPECT_THROW(parseNumbers("1,,2", ',', 3, 3, "--pose"), UsageError);
  EXPECT_THROW(parseNumbers("1,nan,2", ',', 3, 3, "--pose"), UsageError);
  EXPECT_THROW(parseNumbers("1,inf,2", ',', 3, 3, "--pose"), UsageError);
  EXPECT_THROW(parseNumbers("1,2,3x", ',', 3, 3, "--pose"), UsageError);
  EXPECT_THROW(parseNumbers("1e999,2,3", ',', 3, 3, "--pose"), UsageError);
}

TEST(FileIo, AtomicWriteReplacesAndLeavesNoTemporaries) {
  test::TempDir d;
  const std::string p = d / "out.mmm";
  writeOutput(p, asBytes("first"));
  writeOutput(p, asBytes("second"));
  EXPECT_EQ(test::slurp(p), "second");
  std::size_t files = 0;
  for (auto& e : std::filesystem::directory_iterator(d.path)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

TEST(FileIo, UnwritableTargetIsCantCreate) {
  try {
    writeOutput("/nonexistent-dir/x.mmm", asBytes("x"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::cant_create);
  }
}

TEST(FileIo, MissingInputIsNoInput) {
  try {
    readInput("/nonexistent-dir/x.mmm");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::no_input);
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.mmm"), std::string::npos);
  }
  test::TempDir d;
  try {
    readInput(d.path.string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::no_input);
  }
}

}  // namespace
}  // namespace mmm
