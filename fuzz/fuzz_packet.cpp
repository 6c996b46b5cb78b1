// A packet: PHDR, VVEC, VBAS and the packed polytopes (ZPVC, ZPLY, or the 1.5 ZPVX and 1.3 ZPOL) read and checked,
// then each polytope's mesh rebuilt, as mmm-merge does when it applies the packet.
#include "formats/container.hpp"
#include "formats/packet.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "fuzz_support.hpp"

using namespace mmm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes b = fuzz::withValidCrcs(data, size);
  fuzz::expectDataErrorOnly([&] {
    const auto c = formats::parseContainer(b, "fuzz.mmm");
    const auto p = formats::readPacketFile(c, "fuzz.mmm");
    for (const auto& rec : p.polytopes) (void)freespace::buildPolytope(rec, "fuzz.mmm");
  });
  return 0;
}
