#pragma once
// The exact reference for the meeting planner: the paper's integer program (Eq. 5, the rendezvous
// chosen by t_i or fixed) with MTZ subtour elimination, written as an LP file for CBC (Debian
// coinor-cbc) and solved by the `cbc` binary.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "plan/routing.hpp"
#include "support.hpp"

namespace mmm::test {

using plan::kUnreachable;

// The paper's program (Eq. 5 with the meeting chosen by t_i), with MTZ subtour elimination, as an
// LP file; `meeting` >= 0 fixes the rendezvous. Returns CBC's optimal objective.
struct CbcResult {
  std::string status;  // CBC's first solution line: "Optimal - objective value ...", "Stopped on time ...", ...
  double objective = -1;
  bool optimal() const { return status.rfind("Optimal", 0) == 0; }
};
inline CbcResult cbcSolve(const plan::MeetingInstance& inst, int meeting, const test::TempDir& dir, int id, double seconds = 0) {
  const std::size_t R = inst.robots, S = inst.nodes;
  using Terms = std::vector<std::pair<double, std::string>>;
  auto x = [](std::size_t k, std::size_t i, std::size_t j) { return "x_" + std::to_string(k) + "_" + std::to_string(i) + "_" + std::to_string(j); };
  auto t = [&](std::size_t h) { return "t_" + std::to_string(h - R); };
  // Robot k's arcs: from its start or a node, to a node, where a path exists.
  auto arc = [&](std::size_t k, std::size_t i, std::size_t j) {
    return i != j && j >= R && (i == k || i >= R) && inst.time(k, i, j) != kUnreachable;
  };
  std::ostringstream lp;
  lp.precision(17);
  auto write = [&](const Terms& terms) {
    for (const auto& [c, v] : terms) lp << (c < 0 ? " - " : " + ") << std::abs(c) << " " << v;
  };
  int row = 0;
  auto constraint = [&](const Terms& terms, const char* sense, double rhs) {
    lp << " c" << row++ << ":";
    write(terms);
    lp << " " << sense << " " << rhs << "\n";
  };
  Terms obj;
  for (std::size_t k = 0; k < R; ++k)
    for (std::size_t i = 0; i < R + S; ++i)
      for (std::size_t j = R; j < R + S; ++j)
        if (arc(k, i, j)) obj.push_back({inst.time(k, i, j), x(k, i, j)});
  if (inst.makespan_weight > 0) obj.push_back({inst.makespan_weight, "z"});
  lp << "Minimize\n obj:";
  write(obj);
  lp << "\nSubject To\n";
  for (std::size_t k = 0; k < R; ++k) {
    Terms start;
    for (std::size_t j = R; j < R + S; ++j)
      if (arc(k, k, j)) start.push_back({1, x(k, k, j)});
    constraint(start, "=", 1);  // each robot leaves its start once (Eq. 2)
    for (std::size_t h = R; h < R + S; ++h) {
      Terms in, flow, reach;
      for (std::size_t i = 0; i < R + S; ++i)
        if (arc(k, i, h)) in.push_back({1, x(k, i, h)}), flow.push_back({-1, x(k, i, h)});
      for (std::size_t j = R; j < R + S; ++j)
        if (arc(k, h, j)) flow.push_back({1, x(k, h, j)});
      // out - in + t = 0: a node reached is left, unless it is the rendezvous (Eq. 3, 4).
      flow.push_back({1, t(h)});
      constraint(flow, "=", 0);
      in.push_back({0, t(h)});
      constraint(in, "<=", 1);
      reach = in;
      reach.back() = {-1, t(h)};
      constraint(reach, ">=", 0);  // every robot reaches the rendezvous (Eq. 6)
    }
  }
  for (std::size_t h = R; h < R + S; ++h) {
    // Reached once, or by every robot when it is the rendezvous (Eq. 5, 6).
    Terms all;
    for (std::size_t k = 0; k < R; ++k)
      for (std::size_t i = 0; i < R + S; ++i)
        if (arc(k, i, h)) all.push_back({1, x(k, i, h)});
    all.push_back({-double(R - 1), t(h)});
    constraint(all, "=", 1);
  }
  Terms one;
  for (std::size_t h = R; h < R + S; ++h) one.push_back({1, t(h)});
  constraint(one, "=", 1);  // one rendezvous (Eq. 7)
  if (meeting >= 0) constraint({{1, t(R + std::size_t(meeting))}}, "=", 1);
  // MTZ: u_j >= u_i + 1 - (S + 1)(1 - x_ij) between nodes.
  for (std::size_t k = 0; k < R; ++k)
    for (std::size_t i = R; i < R + S; ++i)
      for (std::size_t j = R; j < R + S; ++j)
        if (arc(k, i, j))
          constraint({{1, "u_" + std::to_string(k) + "_" + std::to_string(j)}, {-1, "u_" + std::to_string(k) + "_" + std::to_string(i)},
                      {-double(S + 1), x(k, i, j)}},
                     ">=", -double(S));
  if (inst.makespan_weight > 0)
    for (std::size_t k = 0; k < R; ++k) {
      Terms span = {{1, "z"}};
      for (std::size_t i = 0; i < R + S; ++i)
        for (std::size_t j = R; j < R + S; ++j)
          if (arc(k, i, j)) span.push_back({-inst.time(k, i, j), x(k, i, j)});
      constraint(span, ">=", 0);
    }
  lp << "Bounds\n";
  for (std::size_t k = 0; k < R; ++k)
    for (std::size_t h = R; h < R + S; ++h) lp << " 0 <= u_" << k << "_" << h << " <= " << S << "\n";
  lp << "Binaries\n";
  for (std::size_t h = R; h < R + S; ++h) lp << " " << t(h) << "\n";
  for (std::size_t k = 0; k < R; ++k)
    for (std::size_t i = 0; i < R + S; ++i)
      for (std::size_t j = R; j < R + S; ++j)
        if (arc(k, i, j)) lp << " " << x(k, i, j) << "\n";
  lp << "End\n";
  const std::string model = dir / ("m" + std::to_string(id) + ".lp"), sol = dir / ("m" + std::to_string(id) + ".sol");
  std::ofstream(model) << lp.str();
  const auto r = test::run("cbc " + model + (seconds > 0 ? " sec " + std::to_string(seconds) : std::string()) + " solve solu " + sol);
  EXPECT_EQ(r.code, 0) << r.out;
  CbcResult out;
  std::istringstream first(test::slurp(sol));
  std::getline(first, out.status);
  const auto at = out.status.find("objective value");
  if (at != std::string::npos) out.objective = std::stod(out.status.substr(at + 15));
  return out;
}

// CBC's optimum (the solve must end optimal).
inline double cbcOptimum(const plan::MeetingInstance& inst, int meeting, const test::TempDir& dir, int id) {
  const CbcResult r = cbcSolve(inst, meeting, dir, id);
  EXPECT_TRUE(r.optimal()) << r.status;
  return r.objective;
}

}  // namespace mmm::test
