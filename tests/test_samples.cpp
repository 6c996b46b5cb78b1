// Golden files in formats/samples/: the writers reproduce them byte for byte, and `mmm-info --json
// --full` prints exactly the committed .json beside each. MMM_WRITE_SAMPLES=1 rewrites both (only
// after a deliberate format change, with SPEC.md updated).
#include <gtest/gtest.h>

#include <cstdlib>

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

TEST(GoldenSamples, MmmInfoJsonMatchesTheCommittedOutput) {
  for (const auto& [name, bytes] : test::goldenSamples()) {
    const auto r = test::run(test::toolPath("mmm-info") + " --json --full " + name, kSamples.string());
    ASSERT_EQ(r.code, 0) << r.err;
    const auto expected = kSamples / (name + ".json");
    if (rewriting()) test::spit(expected, ByteSpan(reinterpret_cast<const std::uint8_t*>(r.out.data()), r.out.size()));
    EXPECT_EQ(r.out, test::slurp(expected)) << "mmm-info --json --full " << name;
  }
}

}  // namespace
}  // namespace mmm
