// Golden files in formats/samples/: the writers reproduce them byte for byte, and `mmm-info --json
// --full` prints exactly the committed .json beside each. MMM_WRITE_SAMPLES=1 rewrites both (only
// after a deliberate format change, with SPEC.md updated).
#include <gtest/gtest.h>

#include <cstdlib>

#include "info/describe.hpp"
#include "samples.hpp"
#include "support.hpp"

namespace mmm {
namespace {

const test::fs::path kSamples = test::fs::path(MMM_SOURCE_DIR) / "formats" / "samples";

bool rewriting() {
  const char* w = std::getenv("MMM_WRITE_SAMPLES");
  return w && std::string(w) == "1";
}

TEST(GoldenSamples, WritersReproduceTheCommittedBytes) {
  for (const auto& [name, bytes] : test::goldenSamples()) {
    const auto path = kSamples / name;
    if (rewriting()) test::spit(path, bytes);
    ASSERT_TRUE(test::fs::exists(path)) << path;
    EXPECT_EQ(test::slurpBytes(path), bytes) << name << " differs from what the writer produces";
  }
}

// What mmm-info --json --full prints of each sample, made in process (the library behind the tool,
// printed as the tool prints it), so that this test needs no binary; tests/test_tools.cpp runs the
// binary itself on the same samples.
TEST(GoldenSamples, DescriptionMatchesTheCommittedMmmInfoOutput) {
  for (const auto& [name, bytes] : test::goldenSamples()) {
    info::DescribeOptions o;
    o.full = true;
    const std::string out = info::describeFile(bytes, name, o).dump(2) + "\n";
    const auto expected = kSamples / (name + ".json");
    if (rewriting()) test::spit(expected, ByteSpan(reinterpret_cast<const std::uint8_t*>(out.data()), out.size()));
    EXPECT_EQ(out, test::slurp(expected)) << "mmm-info --json --full " << name;
  }
}

}  // namespace
}  // namespace mmm
