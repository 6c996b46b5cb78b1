// A library file: every chunk read and checked for integrity, then the Environment Library built
// from it (meshes rebuilt, MeshTables, the k-d tree, frontiers computed when the file has none), as
// mmm-frontier, mmm-cluster, mmm-merge and mmm-plan load a library.
#include "formats/container.hpp"
#include "formats/records.hpp"
#include "frontier/environment_library.hpp"
#include "fuzz_support.hpp"

using namespace mmm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes b = fuzz::withValidCrcs(data, size);
  fuzz::expectDataErrorOnly([&] {
    const auto c = formats::parseContainer(b, "fuzz.mmm");
    auto file = formats::readLibraryFile(c, "fuzz.mmm");
    (void)frontier::EnvironmentLibrary::fromFile(std::move(file), "fuzz.mmm");
  });
  return 0;
}
