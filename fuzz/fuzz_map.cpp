// A map: the format recognised by content (OctoMap .bt/.ot, PCD in every encoding, PLY), read into
// the VoxelGrid and described as mmm-info does. The name's extension (MMM_FUZZ_MAP_NAME) is only the
// fallback when the content says nothing. A small voxel budget keeps each run quick: a map that
// would exceed it is refused with exit 65, which is what a reader must do at any budget.
#include "fuzz_support.hpp"
#include "map/map_io.hpp"

using namespace mmm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const ByteSpan bytes(data, size);
  map::MapLoadOptions options;
  options.resolution = 0.25;
  options.max_voxels = std::size_t(1) << 21;
  fuzz::expectDataErrorOnly([&] { (void)map::loadMapBytes(bytes, MMM_FUZZ_MAP_NAME, options); });
  fuzz::expectDataErrorOnly([&] { (void)map::describeMap(bytes, MMM_FUZZ_MAP_NAME, options); });
  return 0;
}
