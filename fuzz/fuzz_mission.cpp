// A mission file (MHDR, one MRTE per robot) and a route file (ROUT), as mmm-plan lonely, mmm-export
// and mmm-render read them.
#include "formats/container.hpp"
#include "fuzz_support.hpp"
#include "plan/mission.hpp"

using namespace mmm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes b = fuzz::withValidCrcs(data, size);
  fuzz::expectDataErrorOnly([&] {
    const auto c = formats::parseContainer(b, "fuzz.mmm");
    if (c.kind == formats::Kind::route)
      (void)plan::readRouteFile(c, "fuzz.mmm");
    else
      (void)plan::readMissionFile(c, "fuzz.mmm");
  });
  return 0;
}
