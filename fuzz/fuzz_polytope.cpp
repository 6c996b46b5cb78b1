// A polytope file: the POLY record decoded, then its mesh rebuilt from the rays (sample offsets,
// sphere flip, convex hull), as every reader of a polytope does.
#include "formats/container.hpp"
#include "formats/records.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "fuzz_support.hpp"

using namespace mmm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes b = fuzz::withValidCrcs(data, size);
  fuzz::expectDataErrorOnly([&] {
    const auto c = formats::parseContainer(b, "fuzz.mmm");
    const auto p = formats::readPolytopeFile(c, "fuzz.mmm");
    (void)freespace::buildPolytope(p.polytope, "fuzz.mmm");
  });
  return 0;
}
