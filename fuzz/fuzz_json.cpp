// The JSON inputs of mmm-plan: robots.json (meeting) or instance.json (matrix), chosen at build time
// (MMM_FUZZ_INSTANCE). formats/PLANNING.md says what each must hold.
#include <string>

#include "fuzz_support.hpp"
#include "plan/plan_library.hpp"

using namespace mmm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expectDataErrorOnly([&] {
#ifdef MMM_FUZZ_INSTANCE
    (void)plan::parseMatrixInstance(text, "instance.json");
#else
    (void)plan::parseRobots(text, "robots.json");
#endif
  });
  return 0;
}
