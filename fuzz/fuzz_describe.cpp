// Everything mmm-info reads, with every record listed (--full): any container or stream, the meshes
// rebuilt to count them. CRCs made valid, as in the record harnesses.
#include "fuzz_support.hpp"
#include "info/describe.hpp"

using namespace mmm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes b = fuzz::withValidCrcs(data, size);
  info::DescribeOptions options;
  options.full = true;
  fuzz::expectDataErrorOnly([&] { (void)info::describeFile(b, "fuzz.mmm", options); });
  return 0;
}
