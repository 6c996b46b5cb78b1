#pragma once
// Coordinated frontier assignment (Burgard, Moors, Stachniss and Schneider 2005, "Coordinated
// multi-robot exploration", IEEE T-RO 21(3), Table I): the target choice of mmm-sim's baselines.
// Every target starts with utility 1; repeatedly the (robot, target) pair with the largest
// U_t - beta * V_t^i is chosen, and every target t' within the sensor's range of the chosen one loses
// P(|t - t'|) = 1 - |t - t'| / range of its utility (what the chosen robot will probably see from
// there). Targets already held by robots that keep them discount the utilities first.
#include <cstddef>
#include <optional>
#include <vector>

#include "core/geometry.hpp"

namespace mmm::sim {

struct AssignmentProblem {
  std::vector<Vec3> targets;                // the candidate target points
  std::vector<double> utility;              // their utilities before any discount (empty: 1 each)
  std::vector<std::vector<double>> cost;    // cost[i][t]: robot i's path length to target t (kUnreachable: none)
  std::vector<Vec3> held;                   // targets robots outside the problem keep (they discount utilities)
  double range = 10;                        // the sensor range, metres (P(d) = 1 - d / range below it)
  double beta = 1;                          // weight of the cost, which is first divided by robot i's largest finite cost
};

// Returns, per robot of `cost`, the index of its target, or nothing when it reaches none.
// Ties go to the lower robot, then the lower target index (deterministic).
std::vector<std::optional<std::size_t>> assignTargets(const AssignmentProblem& p);

}  // namespace mmm::sim
