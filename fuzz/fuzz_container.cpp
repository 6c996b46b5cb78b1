// The container framing and every record reader behind it: the bytes as given (framing, CRCs,
// header) and again with the CRCs made valid (the decoders of each kind and chunk: POLY, LHDR, VVEC,
// FRNT, CLST, FCID, VIEW, SVPT, PHDR, VBAS, ZPVC, ZPVX, ZPLY, ZPOL, MHDR, MRTE, ROUT), as a stream of containers.
#include "formats/container.hpp"
#include "formats/packet.hpp"
#include "formats/records.hpp"
#include "fuzz_support.hpp"
#include "plan/mission.hpp"

using namespace mmm;

namespace {
void readEach(const Bytes& b) {
  for (const auto& c : formats::parseStream(b, "fuzz.mmm")) {
    switch (c.kind) {
      case formats::Kind::polytope: (void)formats::readPolytopeFile(c, "fuzz.mmm"); break;
      case formats::Kind::library: (void)formats::readLibraryFile(c, "fuzz.mmm"); break;
      case formats::Kind::packet: (void)formats::readPacketFile(c, "fuzz.mmm"); break;
      case formats::Kind::mission: (void)plan::readMissionFile(c, "fuzz.mmm"); break;
      case formats::Kind::route: (void)plan::readRouteFile(c, "fuzz.mmm"); break;
    }
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes raw(data, data + size);
  fuzz::expectDataErrorOnly([&] { readEach(raw); });
  fuzz::expectDataErrorOnly([&] { readEach(fuzz::withValidCrcs(data, size)); });
  return 0;
}
