// CBC on the paper's smallest benchmark case (3 robots, 32 super viewpoints), 10 minutes at most:
// what the benchmark's "gap to CBC where CBC finishes within 10 minutes" rests on. Labelled slow
// (not in the default run): ctest --preset release -L slow.
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "cbc_reference.hpp"
#include "plan/routing.hpp"

namespace mmm {
namespace {

TEST(MeetingPlannerSlow, CbcOnThePapersSmallestCaseWithinTenMinutes) {
  if (test::run("command -v cbc").code != 0) GTEST_SKIP() << "cbc (coinor-cbc) is not installed";
  std::mt19937_64 rng(3);
  plan::MeetingInstance inst;
  inst.robots = 3;
  inst.nodes = 32;
  const std::size_t T = inst.terminals();
  std::uniform_real_distribution<double> u(0, 100);
  std::vector<std::array<double, 2>> p(T);
  for (auto& x : p) x = {u(rng), u(rng)};
  inst.length.resize(T * T);
  for (std::size_t a = 0; a < T; ++a)
    for (std::size_t b = 0; b < T; ++b) inst.length[a * T + b] = std::hypot(p[a][0] - p[b][0], p[a][1] - p[b][1]);
  inst.speed.assign(3, 1.0);
  const auto ours = plan::planMeeting(inst, plan::MeetingStrategy::furthest);
  test::TempDir dir;
  const auto cbc = test::cbcSolve(inst, int(ours.meeting), dir, 0, 600);
  std::cout << "ours (50 ms): " << ours.cost << "; CBC (600 s at most): " << cbc.status << std::endl;
  RecordProperty("ours", std::to_string(ours.cost));
  RecordProperty("cbc", cbc.status);
  ASSERT_GT(cbc.objective, 0) << cbc.status;
  if (cbc.optimal()) {
    EXPECT_GE(ours.cost, cbc.objective - 1e-6);
  } else {
    EXPECT_LE(ours.cost, cbc.objective * 1.02) << "CBC's best after 10 minutes beats our 50 ms by more than 2%";
  }
}

}  // namespace
}  // namespace mmm
