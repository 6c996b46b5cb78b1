// The text inputs of mmm-plan: robots.json (meeting), instance.json (matrix, MMM_FUZZ_INSTANCE) or a
// blocked-legs file (lonely --blocked, MMM_FUZZ_LEGS), chosen at build time. formats/PLANNING.md says
// what each must hold.
#include <string>

#include "fuzz_support.hpp"
#include "plan/plan_library.hpp"

using namespace mmm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expectDataErrorOnly([&] {
#if defined(MMM_FUZZ_INSTANCE)
    (void)plan::parseMatrixInstance(text, "instance.json");
#elif defined(MMM_FUZZ_LEGS)
    (void)plan::parseBlockedLegs(text, "legs.txt");
#else
    (void)plan::parseRobots(text, "robots.json");
#endif
  });
  return 0;
}
