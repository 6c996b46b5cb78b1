// Reads an Environment Library with the installed mmm and prints "POLYTOPES FRONTIERS": the live
// frontier facets after MeshTable deletion, as mmm-info counts them.
#include <cstdio>
#include <exception>

#include "core/error.hpp"
#include "formats/records.hpp"
#include "frontier/environment_library.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: count_frontiers LIB.mmm\n");
    return 64;
  }
  try {
    const auto lib = mmm::frontier::EnvironmentLibrary::fromFile(mmm::formats::loadLibraryFile(argv[1]), argv[1]);
    std::printf("%zu %zu\n", lib.size(), lib.frontierCount());
  } catch (const mmm::Error& e) {
    std::fprintf(stderr, "count_frontiers: %s\n", e.what());
    return int(e.code());
  }
  return 0;
}
