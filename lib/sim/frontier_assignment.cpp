#include "sim/frontier_assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mmm::sim {

std::vector<std::optional<std::size_t>> assignTargets(const AssignmentProblem& p) {
  const std::size_t robots = p.cost.size(), targets = p.targets.size();
  std::vector<double> utility = p.utility.size() == targets ? p.utility : std::vector<double>(targets, 1.0);
  auto discount = [&](const Vec3& at) {
    for (std::size_t t = 0; t < targets; ++t) {
      const double d = (p.targets[t] - at).norm();
      if (d < p.range) utility[t] -= 1 - d / p.range;
    }
  };
  for (const auto& h : p.held) discount(h);
  // Costs scaled to [0, 1] per robot, so that beta = 1 weighs them as much as the utilities.
  std::vector<double> scale(robots, 1.0);
  for (std::size_t i = 0; i < robots; ++i) {
    double most = 0;
    for (double c : p.cost[i])
      if (std::isfinite(c)) most = std::max(most, c);
    if (most > 0) scale[i] = 1 / most;
  }
  std::vector<std::optional<std::size_t>> out(robots);
  std::vector<char> done(robots, 0);
  for (std::size_t round = 0; round < robots; ++round) {
    double best = -std::numeric_limits<double>::infinity();
    std::size_t bi = robots, bt = targets;
    for (std::size_t i = 0; i < robots; ++i) {
      if (done[i]) continue;
      for (std::size_t t = 0; t < targets; ++t) {
        const double c = p.cost[i][t];
        if (!std::isfinite(c)) continue;
        const double v = utility[t] - p.beta * c * scale[i];
        if (v > best) best = v, bi = i, bt = t;
      }
    }
    if (bi == robots) break;  // the rest reach no target
    out[bi] = bt;
    done[bi] = 1;
    discount(p.targets[bt]);
  }
  return out;
}

}  // namespace mmm::sim
