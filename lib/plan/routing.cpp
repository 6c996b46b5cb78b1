#include "plan/routing.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>

#include "core/error.hpp"

namespace mmm::plan {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// A local search's allowance: passes when SolveOptions::pass_limit is set (deterministic), else time.
class SearchBudget {
 public:
  explicit SearchBudget(const SolveOptions& o) : o_(o), t0_(Clock::now()) {}
  // Whether another pass may start, when a pass examines only part of the moves: `part` (0..1] of a
  // whole pass is counted, so that a pass limit still means so many passes' worth of work.
  bool another(double part = 1.0) {
    if (o_.pass_limit != 0) {
      const bool ok = passes_ < double(o_.pass_limit);
      passes_ += part;
      return ok;
    }
    return msSince(t0_) < o_.time_budget_ms;
  }
  // Whether time (or passes) remain, without counting a pass.
  bool left() const { return o_.pass_limit != 0 ? passes_ < double(o_.pass_limit) : msSince(t0_) < o_.time_budget_ms; }

 private:
  const SolveOptions& o_;
  Clock::time_point t0_;
  double passes_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Centralized: routes to a fixed meeting.

// The problem as the solvers see it: terminals of the instance, the nodes to route.
struct Routing {
  const MeetingInstance& inst;
  std::uint32_t meet;               // terminal index of the meeting node
  std::vector<std::uint32_t> todo;  // terminal indices of the nodes to route
  double len(std::uint32_t a, std::uint32_t b) const { return inst.lengthBetween(a, b); }
  double time(std::size_t k, std::uint32_t a, std::uint32_t b) const { return inst.time(k, a, b); }
  // Time of robot k along `route` (terminal indices) from its start to the meeting.
  double routeTime(std::size_t k, const std::vector<std::uint32_t>& route) const {
    std::uint32_t at = std::uint32_t(k);
    double t = 0;
    for (auto v : route) t += time(k, at, v), at = v;
    return t + time(k, at, meet);
  }
  double objective(const std::vector<double>& t) const {
    double sum = 0, mx = 0;
    for (double x : t) sum += x, mx = std::max(mx, x);
    return sum + inst.makespan_weight * mx;
  }
};

// Exact, by dynamic programming over subsets: per robot the cheapest path from its start through a
// subset to the meeting (Held-Karp), then the cheapest split of the nodes among the robots (with a
// makespan weight: the Pareto front of (sum, longest) per subset).
std::vector<std::vector<std::uint32_t>> exactRoutes(const Routing& R) {
  const std::size_t n = R.todo.size(), robots = R.inst.robots, full = std::size_t(1) << n;
  // best[k][mask]: robot k's cheapest time covering exactly `mask`, and its order.
  std::vector<std::vector<double>> best(robots, std::vector<double>(full, kUnreachable));
  std::vector<std::vector<std::uint8_t>> last(robots, std::vector<std::uint8_t>(full, 0xff));
  std::vector<double> h(full * n);
  // from[k][mask * n + j]: the node before j on robot k's cheapest path covering mask (0xff: its start).
  std::vector<std::vector<std::uint8_t>> from_of(robots, std::vector<std::uint8_t>(full * n, 0xff));
  for (std::size_t k = 0; k < robots; ++k) {
    auto& from = from_of[k];
    std::fill(h.begin(), h.end(), kUnreachable);
    for (std::size_t j = 0; j < n; ++j) h[(std::size_t(1) << j) * n + j] = R.time(k, std::uint32_t(k), R.todo[j]);
    for (std::size_t mask = 1; mask < full; ++mask)
      for (std::size_t j = 0; j < n; ++j) {
        if (!(mask >> j & 1)) continue;
        const double here = h[mask * n + j];
        if (here == kUnreachable) continue;
        for (std::size_t i = 0; i < n; ++i) {
          if (mask >> i & 1) continue;
          const std::size_t next = mask | std::size_t(1) << i;
          const double t = here + R.time(k, R.todo[j], R.todo[i]);
          if (t < h[next * n + i]) h[next * n + i] = t, from[next * n + i] = std::uint8_t(j);
        }
      }
    best[k][0] = R.time(k, std::uint32_t(k), R.meet);
    for (std::size_t mask = 1; mask < full; ++mask)
      for (std::size_t j = 0; j < n; ++j) {
        if (!(mask >> j & 1) || h[mask * n + j] == kUnreachable) continue;
        const double t = h[mask * n + j] + R.time(k, R.todo[j], R.meet);
        if (t < best[k][mask]) best[k][mask] = t, last[k][mask] = std::uint8_t(j);
      }
  }
  auto pathOf = [&](std::size_t k, std::size_t mask) {
    std::vector<std::uint32_t> out;
    std::size_t j = last[k][mask];
    const auto& fr = from_of[k];
    while (mask) {
      out.push_back(R.todo[j]);
      const std::size_t prev = fr[mask * n + j];
      mask &= ~(std::size_t(1) << j);
      j = prev;
    }
    std::reverse(out.begin(), out.end());
    return out;
  };

  // Split the nodes: front[k][mask] = non-dominated (sum, longest, choice) for robots 0..k covering mask.
  struct Entry {
    double sum, longest;
    std::size_t sub;    // robot k's subset
    std::size_t prev;   // index in front[k-1][mask ^ sub]
  };
  const double w = R.inst.makespan_weight;
  std::vector<std::vector<std::vector<Entry>>> front(robots, std::vector<std::vector<Entry>>(full));
  auto add = [&](std::vector<Entry>& f, Entry e) {
    if (e.sum == kUnreachable) return;
    if (w == 0) {  // only the sum matters: keep one
      if (f.empty() || e.sum < f[0].sum) f.assign(1, e);
      return;
    }
    for (const auto& x : f)
      if (x.sum <= e.sum && x.longest <= e.longest) return;
    std::erase_if(f, [&](const Entry& x) { return e.sum <= x.sum && e.longest <= x.longest; });
    f.push_back(e);
  };
  for (std::size_t mask = 0; mask < full; ++mask) add(front[0][mask], {best[0][mask], best[0][mask], mask, 0});
  for (std::size_t k = 1; k < robots; ++k)
    for (std::size_t mask = 0; mask < full; ++mask)
      for (std::size_t sub = mask;; sub = (sub - 1) & mask) {
        if (best[k][sub] != kUnreachable) {
          const auto& prev = front[k - 1][mask ^ sub];
          for (std::size_t p = 0; p < prev.size(); ++p)
            add(front[k][mask], {prev[p].sum + best[k][sub], std::max(prev[p].longest, best[k][sub]), sub, p});
        }
        if (sub == 0) break;
      }
  const auto& top = front[robots - 1][full - 1];
  if (top.empty()) throw Error(ExitCode::data, "no robot can reach the meeting");
  std::size_t pick = 0;
  for (std::size_t p = 1; p < top.size(); ++p)
    if (top[p].sum + w * top[p].longest < top[pick].sum + w * top[pick].longest) pick = p;
  std::vector<std::vector<std::uint32_t>> routes(robots);
  std::size_t mask = full - 1;
  for (std::size_t k = robots; k-- > 0;) {
    const Entry& e = front[k][mask][pick];
    routes[k] = pathOf(k, e.sub);
    pick = e.prev;
    mask ^= e.sub;
  }
  return routes;
}

// Cheapest-arc construction (the paper's initial solution): repeatedly extend the route whose end
// has the cheapest arc to an unvisited node (the arc's time, plus the makespan weight times any
// growth of the longest route).
std::vector<std::vector<std::uint32_t>> cheapestArc(const Routing& R) {
  const std::size_t robots = R.inst.robots;
  std::vector<std::vector<std::uint32_t>> routes(robots);
  std::vector<std::uint32_t> end(robots);
  std::vector<double> t(robots, 0);
  for (std::size_t k = 0; k < robots; ++k) end[k] = std::uint32_t(k);
  std::vector<bool> done(R.todo.size(), false);
  for (std::size_t step = 0; step < R.todo.size(); ++step) {
    const double longest = *std::max_element(t.begin(), t.end());
    double best = kUnreachable;
    std::size_t bk = 0, bj = 0;
    for (std::size_t k = 0; k < robots; ++k)
      for (std::size_t j = 0; j < R.todo.size(); ++j) {
        if (done[j]) continue;
        const double arc = R.time(k, end[k], R.todo[j]);
        // The robot must still get to the meeting from there.
        if (arc == kUnreachable || R.time(k, R.todo[j], R.meet) == kUnreachable) continue;
        const double score = arc + R.inst.makespan_weight * std::max(0.0, t[k] + arc - longest);
        if (score < best) best = score, bk = k, bj = j;
      }
    if (best == kUnreachable) break;  // (cannot happen: todo holds only nodes some robot can route)
    done[bj] = true;
    t[bk] += R.time(bk, end[bk], R.todo[bj]);
    end[bk] = R.todo[bj];
    routes[bk].push_back(R.todo[bj]);
  }
  return routes;
}

// Guided local search (Voudouris and Tsang; the extended form the paper cites adds aspiration and
// random move order): local search on the cost augmented by lambda x the penalties of the arcs used;
// at each local optimum the arcs of highest utility length / (1 + penalty) are penalised. Moves:
// relocate and or-opt (a chain of 1 to 3 nodes moved, within or between routes, either way round),
// exchange (two nodes swapped), 2-opt (a chain reversed), cross-exchange (two routes' tails
// swapped). The best solution by the true cost is kept.
class GuidedLocalSearch {
 public:
  GuidedLocalSearch(const Routing& R, const SolveOptions& o) : R_(R), o_(o), rng_(o.seed) {
    T_ = R.inst.terminals();
    penalty_.assign(T_ * T_, 0.0);
    // Travel times per distinct speed, computed once as Routing::time computes them (the same
    // values): the search reads millions of them, and a division each is most of its time.
    std::vector<double> speeds;
    for (std::size_t k = 0; k < R.inst.robots; ++k) {
      std::size_t c = 0;
      while (c < speeds.size() && speeds[c] != R.inst.speed[k]) ++c;
      if (c == speeds.size()) {
        speeds.push_back(R.inst.speed[k]);
        times_.emplace_back(T_ * T_);
        for (std::size_t a = 0; a < T_ * T_; ++a) times_.back()[a] = R.inst.length[a] / R.inst.speed[k];
      }
      class_of_.push_back(c);
    }
    // Each node's nearest nodes by length (either way round), for the granular or-opt.
    constexpr std::size_t K = 10;  // (5 and 20 did no better on the benchmark)
    near_.assign(T_, {});
    where_.assign(T_, {SIZE_MAX, 0});
    active_.assign(T_, 0);
    checking_.assign(T_, 0);
    pred_.assign(T_, 0);
    succ_.assign(T_, 0);
    for (const std::uint32_t a : R.todo) {
      std::vector<std::uint32_t> others;
      for (const std::uint32_t b : R.todo)
        if (b != a) others.push_back(b);
      const auto d = [&](std::uint32_t b) { return std::min(R.len(a, b), R.len(b, a)); };
      const std::size_t keep = std::min(K, others.size());
      std::partial_sort(others.begin(), others.begin() + std::ptrdiff_t(keep), others.end(),
                        [&](std::uint32_t x, std::uint32_t y) { return d(x) < d(y) || (d(x) == d(y) && x < y); });
      near_[a].assign(others.begin(), others.begin() + std::ptrdiff_t(keep));
    }
  }

  // `descent_only`: stop at the first local optimum (no penalties).
  std::vector<std::vector<std::uint32_t>> run(std::vector<std::vector<std::uint32_t>> routes, std::size_t& iterations, bool descent_only = false) {
    SearchBudget budget(o_);
    routes_ = std::move(routes);
    best_routes_ = routes_;
    best_cost_ = trueCost(routes_);
    lambda_ = 0;
    bool first_optimum = true;
    std::size_t stalled = 0;  // local optima since the best last improved
    const std::size_t nodes = R_.todo.size();
    activateAll();
    while (descent_only || budget.another(double(std::max<std::size_t>(activeCount(), 1)) / double(std::max<std::size_t>(nodes, 1)))) {
      const bool improved = sweep(iterations);
      const double c = trueCost(routes_);
      if (c < best_cost_ - 1e-12) best_cost_ = c, best_routes_ = routes_, stalled = 0;
      if (improved) continue;
      if (descent_only) break;
      // A local optimum of the augmented cost: penalise.
      if (first_optimum) {
        std::size_t arcs = 0;
        for (const auto& r : routes_) arcs += r.size() + 1;
        lambda_ = 0.1 * c / double(std::max<std::size_t>(arcs, 1));
        first_optimum = false;
        if (lambda_ == 0) break;
      }
      // Penalties alone can keep the search circling one basin for the whole budget: after a tenth
      // as many local optima as there are nodes without a new best (at least 10), start again from
      // the best, ruined and recreated (the penalties stay).
      if (++stalled >= std::max<std::size_t>(10, nodes / 10)) {
        routes_ = ruinRecreate(best_routes_);
        activateAll();
        stalled = 0;
        continue;
      }
      penalise();
    }
    return best_routes_;
  }

 private:
  double tt(std::size_t k, std::uint32_t a, std::uint32_t b) const { return times_[class_of_[k]][std::size_t(a) * T_ + b]; }
  double arcCost(std::size_t k, std::uint32_t a, std::uint32_t b) const {
    return tt(k, a, b) + lambda_ * penalty_[std::size_t(a) * T_ + b];
  }
  // Augmented time of robot k's route (its own part: the makespan is added separately).
  double augmented(std::size_t k, const std::vector<std::uint32_t>& r) const {
    std::uint32_t at = std::uint32_t(k);
    double t = 0;
    for (auto v : r) t += arcCost(k, at, v), at = v;
    return t + arcCost(k, at, R_.meet);
  }
  double trueCost(const std::vector<std::vector<std::uint32_t>>& routes) const {
    std::vector<double> t(routes.size());
    for (std::size_t k = 0; k < routes.size(); ++k) t[k] = R_.routeTime(k, routes[k]);
    return R_.objective(t);
  }
  // The augmented objective given each route's augmented and true times.
  double total(const std::vector<double>& aug, const std::vector<double>& tru) const {
    double s = 0, mx = 0;
    for (std::size_t k = 0; k < aug.size(); ++k) s += aug[k], mx = std::max(mx, tru[k]);
    return s + R_.inst.makespan_weight * mx;
  }

  // One pass over every move, applying each improving one at once (first improvement, moves in a
  // random order of the first route). Returns whether any move improved.
  bool sweep(std::size_t& iterations) {
    const std::size_t robots = routes_.size();
    std::vector<double> aug(robots), tru(robots);
    for (std::size_t k = 0; k < robots; ++k) aug[k] = augmented(k, routes_[k]), tru[k] = R_.routeTime(k, routes_[k]);
    double current = total(aug, tru);
    refreshSummary(aug, tru);
    locate();
    checking_ = active_;
    std::fill(active_.begin(), active_.end(), 0);
    // A move is examined when one of its nodes was active at the start or was woken since.
    auto live = [&](std::uint32_t t) { return isNode(t) && (checking_[t] || active_[t]); };
    bool any = false;
    std::vector<std::uint32_t> a2, b2;
    // Try replacing routes k1 (and k2) by a2 (and b2): keep it when it lowers the augmented cost.
    auto tryRoutes = [&](std::size_t k1, std::size_t k2) {
      const double oa1 = aug[k1], ot1 = tru[k1], oa2 = aug[k2], ot2 = tru[k2];
      aug[k1] = augmented(k1, a2);
      tru[k1] = R_.routeTime(k1, a2);
      if (k2 != k1) aug[k2] = augmented(k2, b2), tru[k2] = R_.routeTime(k2, b2);
      const double next = total(aug, tru);
      if (next < current - 1e-9 && tru[k1] != kUnreachable && tru[k2] != kUnreachable) {
        rememberNeighbours(k1);
        if (k2 != k1) rememberNeighbours(k2);
        wakeChanged(k1, a2);
        if (k2 != k1) wakeChanged(k2, b2);
        // The nodes that lost a neighbour to the move are in the new routes; so are the moved ones.
        routes_[k1] = a2;
        if (k2 != k1) routes_[k2] = b2;
        current = next;
        refreshSummary(aug, tru);
        locate();
        any = true;
        ++iterations;
        return true;
      }
      aug[k1] = oa1, tru[k1] = ot1, aug[k2] = oa2, tru[k2] = ot2;
      return false;
    };
    std::vector<std::size_t> order(robots);
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng_);
    for (const std::size_t k1 : order) {
      // Or-opt and relocate: a chain of 1..3 from k1 to another place (both orientations). Within
      // k1, every place; in another route, the places next to one of the K terminals nearest to
      // either end of the chain (a granular neighbourhood, Toth and Vigo 2003: the far placements
      // are almost never better, and pricing them all is most of a sweep), and either end of it.
      // Each placement is priced in O(1) first (the chain's own arcs once per orientation; within
      // k1, on the route without the chain); only one that looks better is built and checked exactly.
      std::vector<std::uint32_t> chain, rest;
      for (std::size_t len = 1; len <= 3; ++len)
        for (std::size_t i = 0; i + len <= routes_[k1].size(); ++i) {
          // (k1's route changes only by a move, after which this chain's placements end.)
          const auto& s1 = routes_[k1];
          bool woke = false;
          for (std::size_t m = i; m < i + len; ++m) woke |= live(s1[m]) != 0;
          if (!woke) continue;
          chain.assign(s1.begin() + std::ptrdiff_t(i), s1.begin() + std::ptrdiff_t(i + len));
          rest = s1;
          rest.erase(rest.begin() + std::ptrdiff_t(i), rest.begin() + std::ptrdiff_t(i + len));
          const std::uint32_t prev = i == 0 ? std::uint32_t(k1) : s1[i - 1], next = i + len == s1.size() ? R_.meet : s1[i + len];
          double ia = 0, it = 0;
          for (std::size_t m = i; m + 1 < i + len; ++m) ia += arcCost(k1, s1[m], s1[m + 1]), it += tt(k1, s1[m], s1[m + 1]);
          const double rem_aug = aug[k1] - arcCost(k1, prev, chain.front()) - arcCost(k1, chain.back(), next) - ia + arcCost(k1, prev, next);
          const double rem_tru = tru[k1] - tt(k1, prev, chain.front()) - tt(k1, chain.back(), next) - it + tt(k1, prev, next);
          // Whether placing the chain in route k2 (k1: its rest) before position j, reversed or not,
          // looks better; then it is built and tried.
          auto place = [&](std::size_t k2, std::size_t j, int rev) {
            const auto& target = k2 == k1 ? rest : routes_[k2];
            const std::uint32_t u = j == 0 ? std::uint32_t(k2) : target[j - 1], v = j == target.size() ? R_.meet : target[j];
            const std::uint32_t f = rev ? chain.back() : chain.front(), l = rev ? chain.front() : chain.back();
            double in_aug = 0, in_tru = 0;
            for (std::size_t m = 0; m + 1 < len; ++m) {
              const std::uint32_t a = rev ? chain[m + 1] : chain[m], b = rev ? chain[m] : chain[m + 1];
              in_aug += arcCost(k2, a, b), in_tru += tt(k2, a, b);
            }
            const double base_aug = k2 == k1 ? rem_aug : aug[k2], base_tru = k2 == k1 ? rem_tru : tru[k2];
            const double ins_aug = base_aug - arcCost(k2, u, v) + arcCost(k2, u, f) + in_aug + arcCost(k2, l, v);
            const double ins_tru = base_tru - tt(k2, u, v) + tt(k2, u, f) + in_tru + tt(k2, l, v);
            const double next_cost = k2 == k1 ? objectiveWith(k1, ins_aug, ins_tru, k1, ins_aug, ins_tru)
                                              : objectiveWith(k1, rem_aug, rem_tru, k2, ins_aug, ins_tru);
            if (!(next_cost < current - 1e-9)) return false;
            std::vector<std::uint32_t> placed = target;
            placed.insert(placed.begin() + std::ptrdiff_t(j), chain.begin(), chain.end());
            if (rev) std::reverse(placed.begin() + std::ptrdiff_t(j), placed.begin() + std::ptrdiff_t(j + len));
            if (k2 == k1) {
              a2 = std::move(placed);
              return tryRoutes(k1, k1);
            }
            a2 = rest;
            b2 = std::move(placed);
            return tryRoutes(k1, k2);
          };
          const int orientations = len > 1 ? 2 : 1;
          bool moved = false;
          for (std::size_t j = 0; j <= rest.size() && !moved; ++j)
            for (int rev = 0; rev < orientations && !moved; ++rev)
              if (!(j == i && !rev)) moved = place(k1, j, rev);  // (j == i unreversed: the same route)
          for (std::size_t k2 = 0; k2 < robots && !moved; ++k2) {
            if (k2 == k1) continue;
            const std::size_t n2 = routes_[k2].size();
            for (int rev = 0; rev < orientations && !moved; ++rev) moved = place(k2, 0, rev) || place(k2, n2, rev);
          }
          for (int end = 0; end < 2 && !moved; ++end)
            for (std::uint32_t g : near_[end ? chain.back() : chain.front()]) {
              const auto [k2, at] = where_[g];
              if (k2 == k1 || k2 == SIZE_MAX) continue;
              // Next to g: before it (j = at) or after it (j = at + 1), either orientation.
              for (std::size_t j = at; j <= at + 1 && !moved; ++j)
                for (int rev = 0; rev < orientations && !moved; ++rev) moved = place(k2, j, rev);
              if (moved) break;
            }
        }
      // Exchange: swap a node of k1 with one of k2 (k2 >= k1; within k1 as well).
      for (std::size_t i = 0; i < routes_[k1].size(); ++i)
        for (std::size_t k2 = 0; k2 < robots; ++k2)
          for (std::size_t j = 0; j < routes_[k2].size(); ++j) {
            if (k2 == k1 && j <= i) continue;
            if (i >= routes_[k1].size() || j >= routes_[k2].size()) break;
            // (Between routes the pair comes up from both sides: the node of k1 decides.)
            if (!live(routes_[k1][i]) && (k2 != k1 || !live(routes_[k1][j]))) continue;
            if (k2 == k1) {
              // Priced in O(1) first: the arcs around both positions (one shared when adjacent).
              const auto& s1 = routes_[k1];
              const std::uint32_t x = s1[i], y = s1[j];
              const std::uint32_t p1 = i == 0 ? std::uint32_t(k1) : s1[i - 1], n2 = j + 1 == s1.size() ? R_.meet : s1[j + 1];
              auto both = [&](auto&& arc) {
                if (j == i + 1) return -arc(p1, x) - arc(x, y) - arc(y, n2) + arc(p1, y) + arc(y, x) + arc(x, n2);
                const std::uint32_t n1 = s1[i + 1], p2 = s1[j - 1];
                return -arc(p1, x) - arc(x, n1) - arc(p2, y) - arc(y, n2) + arc(p1, y) + arc(y, n1) + arc(p2, x) + arc(x, n2);
              };
              const double da = both([&](std::uint32_t a, std::uint32_t b) { return arcCost(k1, a, b); });
              const double dt = both([&](std::uint32_t a, std::uint32_t b) { return tt(k1, a, b); });
              if (!(objectiveWith(k1, aug[k1] + da, tru[k1] + dt, k1, aug[k1] + da, tru[k1] + dt) < current - 1e-9)) continue;
              a2 = routes_[k1];
              std::swap(a2[i], a2[j]);
              tryRoutes(k1, k1);
            } else {
              // Priced in O(1) first: each node's two arcs replaced by the other's.
              const auto& s1 = routes_[k1];
              const auto& s2 = routes_[k2];
              const std::uint32_t x = s1[i], y = s2[j];
              const std::uint32_t p1 = i == 0 ? std::uint32_t(k1) : s1[i - 1], n1 = i + 1 == s1.size() ? R_.meet : s1[i + 1];
              const std::uint32_t p2 = j == 0 ? std::uint32_t(k2) : s2[j - 1], n2 = j + 1 == s2.size() ? R_.meet : s2[j + 1];
              const double a1 = aug[k1] - arcCost(k1, p1, x) - arcCost(k1, x, n1) + arcCost(k1, p1, y) + arcCost(k1, y, n1);
              const double t1 = tru[k1] - tt(k1, p1, x) - tt(k1, x, n1) + tt(k1, p1, y) + tt(k1, y, n1);
              const double a2v = aug[k2] - arcCost(k2, p2, y) - arcCost(k2, y, n2) + arcCost(k2, p2, x) + arcCost(k2, x, n2);
              const double t2 = tru[k2] - tt(k2, p2, y) - tt(k2, y, n2) + tt(k2, p2, x) + tt(k2, x, n2);
              if (!(objectiveWith(k1, a1, t1, k2, a2v, t2) < current - 1e-9)) continue;
              a2 = routes_[k1];
              b2 = routes_[k2];
              std::swap(a2[i], b2[j]);
              tryRoutes(k1, k2);
            }
          }
      // 2-opt: reverse a chain of k1. Priced in O(1) first from prefix sums of the path's arcs taken
      // forwards and backwards (augmented and true: penalties are per direction, lengths may be too).
      {
        std::vector<std::uint32_t> P;
        std::vector<double> FA, BA, FT, BT;
        auto prefix = [&] {
          P.assign(1, std::uint32_t(k1));
          P.insert(P.end(), routes_[k1].begin(), routes_[k1].end());
          P.push_back(R_.meet);
          FA.assign(P.size(), 0), BA.assign(P.size(), 0), FT.assign(P.size(), 0), BT.assign(P.size(), 0);
          for (std::size_t m = 1; m < P.size(); ++m) {
            FA[m] = FA[m - 1] + arcCost(k1, P[m - 1], P[m]), BA[m] = BA[m - 1] + arcCost(k1, P[m], P[m - 1]);
            FT[m] = FT[m - 1] + tt(k1, P[m - 1], P[m]), BT[m] = BT[m - 1] + tt(k1, P[m], P[m - 1]);
          }
        };
        prefix();
        for (std::size_t i = 0; i + 1 < routes_[k1].size(); ++i)
          for (std::size_t j = i + 1; j < routes_[k1].size(); ++j) {
            // Route positions i..j are path positions a = i + 1 .. b = j + 1.
            const std::size_t a = i + 1, b = j + 1;
            if (!live(P[a - 1]) && !live(P[a]) && !live(P[b]) && !live(P[b + 1])) continue;
            const double na = aug[k1] - arcCost(k1, P[a - 1], P[a]) - arcCost(k1, P[b], P[b + 1]) - (FA[b] - FA[a]) +
                              arcCost(k1, P[a - 1], P[b]) + arcCost(k1, P[a], P[b + 1]) + (BA[b] - BA[a]);
            const double nt = tru[k1] - tt(k1, P[a - 1], P[a]) - tt(k1, P[b], P[b + 1]) - (FT[b] - FT[a]) +
                              tt(k1, P[a - 1], P[b]) + tt(k1, P[a], P[b + 1]) + (BT[b] - BT[a]);
            if (!(objectiveWith(k1, na, nt, k1, na, nt) < current - 1e-9)) continue;
            a2 = routes_[k1];
            std::reverse(a2.begin() + std::ptrdiff_t(i), a2.begin() + std::ptrdiff_t(j + 1));
            if (tryRoutes(k1, k1)) prefix();
          }
      }
      // Cross-exchange: swap the tails of k1 and k2 after positions i and j. Priced in O(1) first
      // from prefix sums of each route's arc lengths and penalties (path start, nodes, meeting).
      for (std::size_t k2 = k1 + 1; k2 < robots; ++k2) {
        std::vector<std::uint32_t> P1, P2;
        std::vector<double> L1, L2, Q1, Q2;  // prefix length and penalty along each path
        auto prefix = [&](std::size_t k, std::vector<std::uint32_t>& P, std::vector<double>& L, std::vector<double>& Q) {
          P.assign(1, std::uint32_t(k));
          P.insert(P.end(), routes_[k].begin(), routes_[k].end());
          P.push_back(R_.meet);
          L.assign(P.size(), 0);
          Q.assign(P.size(), 0);
          for (std::size_t m = 1; m < P.size(); ++m)
            L[m] = L[m - 1] + R_.len(P[m - 1], P[m]), Q[m] = Q[m - 1] + penalty_[std::size_t(P[m - 1]) * T_ + P[m]];
        };
        prefix(k1, P1, L1, Q1);
        prefix(k2, P2, L2, Q2);
        for (std::size_t i = 0; i <= routes_[k1].size(); ++i)
          for (std::size_t j = 0; j <= routes_[k2].size(); ++j) {
            if (i > routes_[k1].size() || j > routes_[k2].size()) break;
            if (i == routes_[k1].size() && j == routes_[k2].size()) continue;
            // New k1: P1[0..i] then P2[j+1..]; new k2: P2[0..j] then P1[i+1..].
            if (!live(P1[i]) && !live(P1[i + 1]) && !live(P2[j]) && !live(P2[j + 1])) continue;
            const double l1 = L1[i] + R_.len(P1[i], P2[j + 1]) + (L2.back() - L2[j + 1]);
            const double q1 = Q1[i] + penalty_[std::size_t(P1[i]) * T_ + P2[j + 1]] + (Q2.back() - Q2[j + 1]);
            const double l2 = L2[j] + R_.len(P2[j], P1[i + 1]) + (L1.back() - L1[i + 1]);
            const double q2 = Q2[j] + penalty_[std::size_t(P2[j]) * T_ + P1[i + 1]] + (Q1.back() - Q1[i + 1]);
            const double t1 = l1 / R_.inst.speed[k1], t2 = l2 / R_.inst.speed[k2];
            if (!(objectiveWith(k1, t1 + lambda_ * q1, t1, k2, t2 + lambda_ * q2, t2) < current - 1e-9)) continue;
            a2.assign(routes_[k1].begin(), routes_[k1].begin() + std::ptrdiff_t(i));
            a2.insert(a2.end(), routes_[k2].begin() + std::ptrdiff_t(j), routes_[k2].end());
            b2.assign(routes_[k2].begin(), routes_[k2].begin() + std::ptrdiff_t(j));
            b2.insert(b2.end(), routes_[k1].begin() + std::ptrdiff_t(i), routes_[k1].end());
            if (tryRoutes(k1, k2)) prefix(k1, P1, L1, Q1), prefix(k2, P2, L2, Q2);
          }
      }
    }
    return any;
  }

  // Fast local search (Voudouris and Tsang's companion of GLS): a sweep examines only the moves that
  // involve an active node. Every node starts active; a node whose moves all fail goes quiet; a move
  // wakes the nodes whose neighbours it changed, a penalty the ends of the penalised arc.
  bool isNode(std::uint32_t t) const { return t >= R_.inst.robots && t != R_.meet; }
  void activateAll() {
    std::fill(active_.begin(), active_.end(), 0);
    for (auto t : R_.todo) active_[t] = 1;
  }
  std::size_t activeCount() const { return std::size_t(std::count(active_.begin(), active_.end(), 1)); }
  void wake(std::uint32_t t) {
    if (isNode(t)) active_[t] = 1;
  }
  // Wakes the nodes of `now` (robot k's new route) whose predecessor or successor differs from
  // what the old routes gave them (pred_, succ_, filled from the routes before the move).
  void wakeChanged(std::size_t k, const std::vector<std::uint32_t>& now) {
    for (std::size_t p = 0; p < now.size(); ++p) {
      const std::uint32_t before = p == 0 ? std::uint32_t(k) : now[p - 1], after = p + 1 == now.size() ? R_.meet : now[p + 1];
      if (pred_[now[p]] != before || succ_[now[p]] != after) active_[now[p]] = 1;
    }
  }
  void rememberNeighbours(std::size_t k) {
    const auto& r = routes_[k];
    for (std::size_t p = 0; p < r.size(); ++p)
      pred_[r[p]] = p == 0 ? std::uint32_t(k) : r[p - 1], succ_[r[p]] = p + 1 == r.size() ? R_.meet : r[p + 1];
  }

  // where_[terminal]: its route and position in the current routes (route SIZE_MAX: not routed).
  void locate() {
    std::fill(where_.begin(), where_.end(), std::pair<std::size_t, std::size_t>{SIZE_MAX, 0});
    for (std::size_t k = 0; k < routes_.size(); ++k)
      for (std::size_t p = 0; p < routes_[k].size(); ++p) where_[routes_[k][p]] = {k, p};
  }

  // What objectiveWith needs of the current routes: the sum of their augmented times, and the three
  // longest true times with their robots (the longest of the others when one or two routes change).
  void refreshSummary(const std::vector<double>& aug, const std::vector<double>& tru) {
    sum_aug_ = 0;
    for (double x : aug) sum_aug_ += x;
    top_.fill({-1.0, SIZE_MAX});
    for (std::size_t k = 0; k < tru.size(); ++k) {
      std::pair<double, std::size_t> e{tru[k], k};
      for (auto& t : top_)
        if (e.first > t.first) std::swap(e, t);
    }
    aug_ = &aug;
  }

  // The augmented objective with robots k1 and k2's (augmented, true) times replaced (k2 may equal
  // k1), in O(1) from refreshSummary's figures.
  double objectiveWith(std::size_t k1, double a1, double t1, std::size_t k2, double a2, double t2) const {
    const auto& aug = *aug_;
    double sum = sum_aug_ - aug[k1] + a1;
    double mx = t1;
    if (k2 != k1) sum += a2 - aug[k2], mx = std::max(mx, t2);
    for (const auto& t : top_)
      if (t.second != k1 && t.second != k2) {
        if (t.second != SIZE_MAX) mx = std::max(mx, t.first);
        break;
      }
    return sum + R_.inst.makespan_weight * mx;
  }

  // Ruin and recreate (Schrimpf et al. 2000; removal of nearby nodes as in Christiaens and Vanden
  // Berghe 2020): from the best solution, a random node and up to half of the others nearest to it
  // are taken out, then put back one by one in random order, each where it raises the true cost least.
  // GLS can circle one basin for its whole budget; this moves it to a neighbouring one. Returns `from`
  // unchanged when a node has no place with paths to and from it.
  std::vector<std::vector<std::uint32_t>> ruinRecreate(const std::vector<std::vector<std::uint32_t>>& from) {
    std::vector<std::uint32_t> all;
    for (const auto& r : from) all.insert(all.end(), r.begin(), r.end());
    if (all.size() < 2) return from;
    // (Up to a sixth or a third gave worst cases of 2.2-2.8% on the benchmark's 10-robot case at
    // 100 ms; up to half, 1.9%.)
    const std::size_t most = std::max<std::size_t>(2, all.size() / 2);
    const std::size_t q = 2 + rng_() % (most - 1);
    const std::uint32_t seed = all[rng_() % all.size()];
    std::sort(all.begin(), all.end(), [&](std::uint32_t a, std::uint32_t b) {
      const double da = R_.len(seed, a), db = R_.len(seed, b);
      return da < db || (da == db && a < b);
    });
    std::vector<std::uint32_t> out(all.begin(), all.begin() + std::ptrdiff_t(std::min(q, all.size())));
    std::vector<bool> removed(R_.inst.terminals(), false);
    for (auto v : out) removed[v] = true;
    auto routes = from;
    for (auto& r : routes) std::erase_if(r, [&](std::uint32_t v) { return removed[v]; });
    std::shuffle(out.begin(), out.end(), rng_);
    std::vector<double> t(routes.size());
    for (std::size_t k = 0; k < routes.size(); ++k) t[k] = R_.routeTime(k, routes[k]);
    const double w = R_.inst.makespan_weight;
    for (auto x : out) {
      const double longest = *std::max_element(t.begin(), t.end());
      double best = kUnreachable;
      std::size_t bk = 0, bj = 0;
      for (std::size_t k = 0; k < routes.size(); ++k) {
        const auto& r = routes[k];
        for (std::size_t j = 0; j <= r.size(); ++j) {
          const std::uint32_t u = j == 0 ? std::uint32_t(k) : r[j - 1], v = j == r.size() ? R_.meet : r[j];
          const double d = tt(k, u, x) + tt(k, x, v) - tt(k, u, v);
          if (!std::isfinite(d)) continue;
          const double cost = d + w * std::max(0.0, t[k] + d - longest);
          if (cost < best) best = cost, bk = k, bj = j;
        }
      }
      if (best == kUnreachable) return from;
      const auto& r = routes[bk];
      const std::uint32_t u = bj == 0 ? std::uint32_t(bk) : r[bj - 1], v = bj == r.size() ? R_.meet : r[bj];
      t[bk] += tt(bk, u, x) + tt(bk, x, v) - tt(bk, u, v);
      routes[bk].insert(routes[bk].begin() + std::ptrdiff_t(bj), x);
    }
    return routes;
  }

  void penalise() {
    double top = -1;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> arcs;
    for (std::size_t k = 0; k < routes_.size(); ++k) {
      std::uint32_t at = std::uint32_t(k);
      auto consider = [&](std::uint32_t a, std::uint32_t b) {
        const double u = R_.len(a, b) / (1.0 + penalty_[std::size_t(a) * T_ + b]);
        if (u > top + 1e-12) top = u, arcs.assign(1, {a, b});
        else if (std::abs(u - top) <= 1e-12) arcs.push_back({a, b});
      };
      for (auto v : routes_[k]) consider(at, v), at = v;
      consider(at, R_.meet);
    }
    for (const auto& [a, b] : arcs) penalty_[std::size_t(a) * T_ + b] += 1, wake(a), wake(b);
  }

  const Routing& R_;
  SolveOptions o_;
  std::mt19937_64 rng_;
  std::size_t T_ = 0;
  std::vector<double> penalty_;
  std::vector<std::vector<double>> times_;  // per distinct speed: T x T travel times
  std::vector<std::size_t> class_of_;       // per robot: its speed's index
  std::vector<std::vector<std::uint32_t>> near_;                 // per terminal: the nearest nodes
  std::vector<std::pair<std::size_t, std::size_t>> where_;       // per terminal: route, position
  std::vector<char> active_, checking_;                          // per terminal: fast local search's bits
  std::vector<std::uint32_t> pred_, succ_;                       // per terminal: neighbours before a move
  double lambda_ = 0;
  double sum_aug_ = 0;
  std::array<std::pair<double, std::size_t>, 3> top_{};
  const std::vector<double>* aug_ = nullptr;
  std::vector<std::vector<std::uint32_t>> routes_, best_routes_;
  double best_cost_ = 0;
};

}  // namespace

void evaluate(const MeetingInstance& inst, MeetingPlan& plan) {
  const Routing R{inst, std::uint32_t(inst.robots + plan.meeting), {}};
  plan.route_time.assign(inst.robots, 0);
  plan.total = plan.makespan = 0;
  for (std::size_t k = 0; k < inst.robots; ++k) {
    std::vector<std::uint32_t> terms;
    for (auto v : plan.routes[k]) terms.push_back(std::uint32_t(inst.robots + v));
    plan.route_time[k] = R.routeTime(k, terms);
    plan.total += plan.route_time[k];
    plan.makespan = std::max(plan.makespan, plan.route_time[k]);
  }
  plan.cost = plan.total + inst.makespan_weight * plan.makespan;
}

std::uint32_t chooseMeeting(const MeetingInstance& inst, MeetingStrategy strategy) {
  double best = strategy == MeetingStrategy::nearest ? kUnreachable : -1;
  std::uint32_t pick = std::uint32_t(inst.nodes);
  for (std::uint32_t v = 0; v < inst.nodes; ++v) {
    double d = 0;
    for (std::size_t k = 0; k < inst.robots; ++k) d += inst.time(k, k, inst.robots + v);
    if (d == kUnreachable) continue;
    if (strategy == MeetingStrategy::nearest ? d < best : d > best) best = d, pick = v;
  }
  if (pick == inst.nodes) throw Error(ExitCode::data, "no super viewpoint is reachable by every robot: no rendezvous");
  return pick;
}

namespace {

// planRoutes, with `descent_only` for the Shortest strategy's first pass over every candidate.
MeetingPlan routesTo(const MeetingInstance& inst, std::uint32_t meeting, const SolveOptions& o, bool descent_only);

}  // namespace

MeetingPlan planRoutes(const MeetingInstance& inst, std::uint32_t meeting, const SolveOptions& o) { return routesTo(inst, meeting, o, false); }

namespace {

MeetingPlan routesTo(const MeetingInstance& inst, std::uint32_t meeting, const SolveOptions& o, bool descent_only) {
  if (inst.robots == 0) throw Error(ExitCode::data, "a meeting needs at least one robot");
  Routing R{inst, std::uint32_t(inst.robots + meeting), {}};
  MeetingPlan plan;
  plan.meeting = meeting;
  for (std::size_t k = 0; k < inst.robots; ++k)
    if (R.time(k, std::uint32_t(k), R.meet) == kUnreachable)
      throw Error(ExitCode::data, "robot " + std::to_string(k) + " cannot reach the rendezvous (node " + std::to_string(meeting) + ")");
  for (std::uint32_t v = 0; v < inst.nodes; ++v) {
    if (v == meeting) continue;
    const std::uint32_t t = std::uint32_t(inst.robots + v);
    // Routable when some robot can get there from its start and on to the meeting.
    bool ok = false;
    for (std::size_t k = 0; k < inst.robots && !ok; ++k) ok = R.time(k, std::uint32_t(k), t) != kUnreachable && R.time(k, t, R.meet) != kUnreachable;
    if (ok) R.todo.push_back(t);
    else plan.unreachable.push_back(v);
  }
  std::vector<std::vector<std::uint32_t>> routes;
  const bool exact = R.todo.size() <= o.exact_limit && (inst.makespan_weight == 0 || R.todo.size() <= std::min<std::size_t>(o.exact_limit, 10));
  if (exact) {
    routes = exactRoutes(R);
    plan.exact = true;
  } else {
    GuidedLocalSearch gls(R, o);
    routes = gls.run(cheapestArc(R), plan.iterations, descent_only);
  }
  plan.routes.assign(inst.robots, {});
  for (std::size_t k = 0; k < inst.robots; ++k)
    for (auto t : routes[k]) plan.routes[k].push_back(std::uint32_t(t - inst.robots));
  evaluate(inst, plan);
  return plan;
}

}  // namespace

MeetingPlan planMeeting(const MeetingInstance& inst, MeetingStrategy strategy, const SolveOptions& o) {
  if (strategy != MeetingStrategy::shortest) return planRoutes(inst, chooseMeeting(inst, strategy), o);
  // Shortest: every node every robot can reach, routed; the cheapest (ties: the lowest index).
  std::vector<std::uint32_t> candidates;
  for (std::uint32_t v = 0; v < inst.nodes; ++v) {
    bool ok = true;
    for (std::size_t k = 0; k < inst.robots && ok; ++k) ok = inst.time(k, k, inst.robots + v) != kUnreachable;
    if (ok) candidates.push_back(v);
  }
  if (candidates.empty()) throw Error(ExitCode::data, "no super viewpoint is reachable by every robot: no rendezvous");
  // Every candidate routed (exactly when small; else construction and one descent of the local
  // search), the best kept (ties: the lowest index); when the routes were not exact, the best
  // candidate is then searched with the whole budget.
  MeetingPlan best;
  bool have = false;
  std::size_t iterations = 0;
  for (auto v : candidates) {
    MeetingPlan p = routesTo(inst, v, o, true);
    iterations += p.iterations;
    // Nodes left out count against a candidate: prefer the rendezvous that routes the most.
    if (!have || p.unreachable.size() < best.unreachable.size() ||
        (p.unreachable.size() == best.unreachable.size() && p.cost < best.cost - 1e-9)) {
      best = std::move(p);
      have = true;
    }
  }
  if (!best.exact) {
    MeetingPlan searched = planRoutes(inst, best.meeting, o);
    iterations += searched.iterations;
    if (searched.cost <= best.cost) best = std::move(searched);
  }
  best.iterations = iterations;
  return best;
}

// ---------------------------------------------------------------------------------------------
// Decentralized: orienteering with a hard deadline.

void evaluate(const LonelyInstance& inst, LonelyRoute& route) {
  std::size_t at = 0;
  route.time = 0;
  route.value = 0;
  route.score = 0;
  for (auto v : route.visit) {
    route.time += inst.at(at, v + 2);
    route.value += inst.value[v];
    route.score += inst.urgency > 0 ? inst.value[v] * std::exp(-route.time / inst.urgency) : inst.value[v];
    at = v + 2;
  }
  route.time += inst.at(at, 1);
}

namespace {

// The score and time of the route whose k-th of `size` nodes is node(k), summed as evaluate() sums
// them (urgency > 0).
template <class Node>
std::pair<double, double> scoreAndTimeOf(const LonelyInstance& inst, std::size_t size, Node&& node) {
  std::size_t at = 0;
  double t = 0, score = 0;
  for (std::size_t k = 0; k < size; ++k) {
    const std::size_t v = node(k);
    t += inst.at(at, v + 2);
    score += inst.value[v] * std::exp(-t / inst.urgency);
    at = v + 2;
  }
  return {score, t + inst.at(at, 1)};
}

// The same visits in the order worth the most soonest (urgency > 0): an or-opt move (one visit to
// another place) or a 2-opt move (a stretch reversed) is taken when it raises the score and keeps the
// deadline, until none does or the passes run out. The solvers choose what fits by the deadline and
// string it in the quickest order, which leaves what lies near the robot for the way back when the
// rendezvous lies beyond it: a robot sent to clear a hole 30 s away went a minute the other way
// first and came back for it 200 s later, the last 1% of the map (`medium`, 2 robots, seed 11).
void orderByUrgency(const LonelyInstance& inst, std::vector<std::uint32_t>& visit, const SolveOptions& o) {
  if (!(inst.urgency > 0) || visit.size() < 2) return;
  SearchBudget budget(o);
  const std::size_t n = visit.size();
  double best = scoreAndTimeOf(inst, n, [&](std::size_t k) { return visit[k]; }).first;
  for (bool better = true; better && budget.another();) {
    better = false;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        if (i == j) continue;
        // Position i's visit moved to position j.
        const auto [s, t] = scoreAndTimeOf(inst, n, [&](std::size_t k) {
          if (k == j) return visit[i];
          const std::size_t r = k < j ? k : k - 1;  // position in the route without i
          return visit[r < i ? r : r + 1];
        });
        if (t <= inst.budget && s > best + 1e-9) {
          const auto moved = visit[i];
          visit.erase(visit.begin() + std::ptrdiff_t(i));
          visit.insert(visit.begin() + std::ptrdiff_t(j), moved);
          best = s, better = true;
        }
      }
    for (std::size_t i = 0; i + 1 < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        const auto [s, t] = scoreAndTimeOf(inst, n, [&](std::size_t k) { return k < i || k > j ? visit[k] : visit[i + j - k]; });
        if (t <= inst.budget && s > best + 1e-9) {
          std::reverse(visit.begin() + std::ptrdiff_t(i), visit.begin() + std::ptrdiff_t(j + 1));
          best = s, better = true;
        }
      }
  }
}

double routeTime(const LonelyInstance& inst, const std::vector<std::uint32_t>& visit) {
  std::size_t at = 0;
  double t = 0;
  for (auto v : visit) t += inst.at(at, v + 2), at = v + 2;
  return t + inst.at(at, 1);
}

// Exact for few worthwhile nodes: the quickest path through every subset (Held-Karp), then the most
// valuable subset that makes the deadline (ties: the quickest).
std::vector<std::uint32_t> exactLonely(const LonelyInstance& inst, const std::vector<std::uint32_t>& cand) {
  const std::size_t n = cand.size(), full = std::size_t(1) << n;
  std::vector<double> h(full * n, kUnreachable);
  std::vector<std::uint8_t> from(full * n, 0xff);
  for (std::size_t j = 0; j < n; ++j) h[(std::size_t(1) << j) * n + j] = inst.at(0, cand[j] + 2);
  for (std::size_t mask = 1; mask < full; ++mask)
    for (std::size_t j = 0; j < n; ++j) {
      if (!(mask >> j & 1)) continue;
      const double here = h[mask * n + j];
      if (here > inst.budget) continue;  // (times only grow)
      for (std::size_t i = 0; i < n; ++i) {
        if (mask >> i & 1) continue;
        const std::size_t next = mask | std::size_t(1) << i;
        const double t = here + inst.at(cand[j] + 2, cand[i] + 2);
        if (t < h[next * n + i]) h[next * n + i] = t, from[next * n + i] = std::uint8_t(j);
      }
    }
  double best_value = 0, best_time = inst.at(0, 1);
  std::size_t best_mask = 0, best_last = 0;
  for (std::size_t mask = 1; mask < full; ++mask) {
    double value = 0;
    for (std::size_t j = 0; j < n; ++j)
      if (mask >> j & 1) value += inst.value[cand[j]];
    for (std::size_t j = 0; j < n; ++j) {
      if (!(mask >> j & 1) || h[mask * n + j] == kUnreachable) continue;
      const double t = h[mask * n + j] + inst.at(cand[j] + 2, 1);
      if (t > inst.budget) continue;
      if (value > best_value + 1e-12 || (value >= best_value - 1e-12 && t < best_time))
        best_value = value, best_time = t, best_mask = mask, best_last = j;
    }
  }
  std::vector<std::uint32_t> out;
  for (std::size_t mask = best_mask, j = best_last; mask;) {
    out.push_back(cand[j]);
    const std::size_t prev = from[mask * n + j];
    mask &= ~(std::size_t(1) << j);
    j = prev;
  }
  std::reverse(out.begin(), out.end());
  return out;
}

// The time of `visit` with one change, summed in the changed order as routeTime() sums the changed
// vector (so the same number, bit for bit), without building it: `node(k)` is the changed route's
// k-th of `size` nodes.
template <class Node>
double routeTimeOf(const LonelyInstance& inst, std::size_t size, Node&& node) {
  std::size_t at = 0;
  double t = 0;
  for (std::size_t k = 0; k < size; ++k) {
    const std::size_t v = node(k) + 2;
    t += inst.at(at, v), at = v;
  }
  return t + inst.at(at, 1);
}

// A bound on how far a route's time summed in order can lie from the same time found as the current
// time plus a change's few arcs (`scale`: the magnitude of the times involved): moves are screened
// by the difference and only those within this of being taken are summed exactly, so every decision
// is the one the exact sums make.
double roundingSlack(std::size_t nodes, double scale) { return 1e-13 * double(nodes + 8) * std::max(1.0, scale); }

// Local search that only accepts feasible changes that do not lower the value: cheapest insertion
// of the best value per added second, 2-opt and or-opt to shorten, swaps that raise the value. Each
// move is priced by its few changed arcs first and summed exactly only when it may be taken.
void improveLonely(const LonelyInstance& inst, const std::vector<std::uint32_t>& cand, std::vector<std::uint32_t>& visit,
                   const SolveOptions& o, std::size_t& iterations) {
  SearchBudget budget(o);
  // Terminal of route position k (-1: the robot, size: the meeting) of a route of `size` nodes.
  auto term = [&](const std::vector<std::uint32_t>& r, std::ptrdiff_t k) -> std::size_t {
    return k < 0 ? 0 : std::size_t(k) >= r.size() ? 1 : r[std::size_t(k)] + 2;
  };
  auto shorten = [&] {
    bool better = true;
    while (better && budget.another()) {
      better = false;
      const double now = routeTime(inst, visit);
      const std::size_t n = visit.size();
      // 2-opt: positions i..j reversed.
      for (std::size_t i = 0; i + 1 < n && !better; ++i)
        for (std::size_t j = i + 1; j < n && !better; ++j) {
          const std::size_t p = term(visit, std::ptrdiff_t(i) - 1), q = term(visit, std::ptrdiff_t(j) + 1);
          double delta = inst.at(p, visit[j] + 2) + inst.at(visit[i] + 2, q) - inst.at(p, visit[i] + 2) - inst.at(visit[j] + 2, q);
          for (std::size_t k = i; k < j; ++k) delta += inst.at(visit[k + 1] + 2, visit[k] + 2) - inst.at(visit[k] + 2, visit[k + 1] + 2);
          if (!(delta < -1e-9 + roundingSlack(n, now + std::abs(delta)))) continue;  // (NaN, infinity: no path)
          const double t = routeTimeOf(inst, n, [&](std::size_t k) { return k < i || k > j ? visit[k] : visit[i + j - k]; });
          if (t < now - 1e-9) {
            std::reverse(visit.begin() + std::ptrdiff_t(i), visit.begin() + std::ptrdiff_t(j + 1));
            better = true, ++iterations;
          }
        }
      // Or-opt of one node: position i moved to position j.
      for (std::size_t i = 0; i < n && !better; ++i)
        for (std::size_t j = 0; j <= n - 1 && !better; ++j) {
          if (j == i) continue;
          const std::size_t x = visit[i] + 2;
          const std::size_t a = term(visit, std::ptrdiff_t(i) - 1), b = term(visit, std::ptrdiff_t(i) + 1);
          // In the route without x, x goes between positions j - 1 and j of that route.
          auto without = [&](std::ptrdiff_t k) { return term(visit, k < std::ptrdiff_t(i) ? k : k + 1); };
          const std::size_t u = without(std::ptrdiff_t(j) - 1), w = without(std::ptrdiff_t(j));
          const double delta = inst.at(a, b) - inst.at(a, x) - inst.at(x, b) + inst.at(u, x) + inst.at(x, w) - inst.at(u, w);
          if (!(delta < -1e-9 + roundingSlack(n, now + std::abs(delta)))) continue;
          const double t = routeTimeOf(inst, n, [&](std::size_t k) {
            if (k == j) return visit[i];
            const std::size_t r = k < j ? k : k - 1;  // position in the route without x
            return visit[r < i ? r : r + 1];
          });
          if (t < now - 1e-9) {
            const auto moved = visit[i];
            visit.erase(visit.begin() + std::ptrdiff_t(i));
            visit.insert(visit.begin() + std::ptrdiff_t(j), moved);
            better = true, ++iterations;
          }
        }
    }
  };
  std::vector<double> approx;
  for (bool changed = true; changed && budget.left();) {
    changed = false;
    shorten();
    std::vector<bool> in(inst.nodes, false);
    for (auto v : visit) in[v] = true;
    const double now = routeTime(inst, visit);
    // Insertion: the unvisited node with the most value per added second that still fits.
    double best_ratio = 0;
    std::size_t best_node = 0, best_pos = 0;
    bool found = false;
    for (auto c : cand) {
      if (in[c]) continue;
      for (std::size_t p = 0; p <= visit.size(); ++p) {
        const std::size_t a = p == 0 ? 0 : visit[p - 1] + 2, b = p == visit.size() ? 1 : visit[p] + 2;
        const double added = inst.at(a, c + 2) + inst.at(c + 2, b) - inst.at(a, b);
        if (now + added > inst.budget) continue;
        const double ratio = inst.value[c] / std::max(added, 1e-9);
        if (!found || ratio > best_ratio) best_ratio = ratio, best_node = c, best_pos = p, found = true;
      }
    }
    if (found) {
      visit.insert(visit.begin() + std::ptrdiff_t(best_pos), std::uint32_t(best_node));
      changed = true;
      ++iterations;
      continue;
    }
    // Swap: a visited node out, a more valuable one in, at its cheapest place, if it fits. The
    // cheapest place is found among the places priced within the rounding slack of the cheapest.
    const std::size_t n = visit.size();
    for (std::size_t i = 0; i < n && !changed; ++i) {
      // The route without position i: its time exactly, and its terminal at position k.
      const double rest = routeTimeOf(inst, n - 1, [&](std::size_t k) { return visit[k < i ? k : k + 1]; });
      auto without = [&](std::ptrdiff_t k) { return term(visit, k < std::ptrdiff_t(i) ? k : k + 1); };
      const std::size_t x = visit[i] + 2;
      for (auto c : cand) {
        if (in[c] || inst.value[c] <= inst.value[visit[i]] + 1e-12) continue;
        // c at place p of the route without i: between its positions p - 1 and p.
        approx.assign(n, kUnreachable);
        double low = kUnreachable;
        for (std::size_t p = 0; p < n; ++p) {
          const std::size_t u = without(std::ptrdiff_t(p) - 1), w = without(std::ptrdiff_t(p));
          // At place i, c takes x's own place: priced from the current route, which has paths
          // (the route without x may have none: the arc that bridges x's place). Elsewhere that
          // bridge is in the route, and `rest` is infinite when it has no path.
          const double t = p == i ? now - inst.at(u, x) - inst.at(x, w) + inst.at(u, c + 2) + inst.at(c + 2, w)
                                  : rest + inst.at(u, c + 2) + inst.at(c + 2, w) - inst.at(u, w);
          if (t == t) approx[p] = t, low = std::min(low, t);  // (NaN: a leg without a path)
        }
        if (low == kUnreachable) continue;
        const double slack = roundingSlack(n, low);
        if (low - slack > inst.budget) continue;  // no place fits, exactly summed either
        double best_t = kUnreachable;
        std::size_t pos = 0;
        for (std::size_t p = 0; p < n; ++p) {
          if (!(approx[p] <= low + 2 * slack)) continue;
          const double t = routeTimeOf(inst, n, [&](std::size_t k) {
            if (k == p) return std::uint32_t(c);
            const std::size_t r = k < p ? k : k - 1;
            return visit[r < i ? r : r + 1];
          });
          if (t < best_t) best_t = t, pos = p;
        }
        if (best_t <= inst.budget) {
          visit.erase(visit.begin() + std::ptrdiff_t(i));
          visit.insert(visit.begin() + std::ptrdiff_t(pos), c);
          changed = true;
          ++iterations;
          break;
        }
      }
    }
  }
}

}  // namespace

LonelyRoute planLonely(const LonelyInstance& inst, const std::vector<std::uint32_t>& warm, const SolveOptions& o) {
  LonelyRoute out;
  if (inst.at(0, 1) == kUnreachable) throw Error(ExitCode::data, "the robot has no path to the meeting position");
  if (inst.at(0, 1) > inst.budget) {
    // The documented fallback: straight to the meeting, late.
    out.late = true;
    evaluate(inst, out);
    return out;
  }
  // The warm start, repaired: known nodes worth something, once each, reachable legs, then within
  // the deadline. (A node that lost its value since, say one a meeting gave another robot, is a
  // detour for nothing: the search below never takes one out, so it must not come in.)
  std::vector<bool> seen(inst.nodes, false);
  for (auto v : warm) {
    if (v >= inst.nodes || seen[v] || !(inst.value[v] > 0)) continue;
    seen[v] = true;
    out.visit.push_back(v);
  }
  auto legsFinite = [&] { return routeTime(inst, out.visit) != kUnreachable; };
  while (!legsFinite()) {
    // Drop the first node with a leg that has no path.
    std::size_t at = 0;
    for (std::size_t i = 0; i < out.visit.size(); ++i) {
      if (inst.at(at, out.visit[i] + 2) == kUnreachable || inst.at(out.visit[i] + 2, i + 1 < out.visit.size() ? out.visit[i + 1] + 2 : 1) == kUnreachable) {
        out.visit.erase(out.visit.begin() + std::ptrdiff_t(i));
        break;
      }
      at = out.visit[i] + 2;
    }
  }
  while (routeTime(inst, out.visit) > inst.budget) {
    double best = -1;
    std::size_t drop = 0;
    for (std::size_t i = 0; i < out.visit.size(); ++i) {
      auto v = out.visit;
      v.erase(v.begin() + std::ptrdiff_t(i));
      const double saved = routeTime(inst, out.visit) - routeTime(inst, v);
      const double score = saved / std::max(inst.value[out.visit[i]], 1e-9);
      if (score > best) best = score, drop = i;
    }
    out.visit.erase(out.visit.begin() + std::ptrdiff_t(drop));
  }
  // Candidates: worthwhile nodes the robot can reach and leave toward the meeting.
  std::vector<std::uint32_t> cand;
  for (std::uint32_t v = 0; v < inst.nodes; ++v)
    if (inst.value[v] > 0 && inst.at(0, v + 2) + inst.at(v + 2, 1) <= inst.budget) cand.push_back(v);
  LonelyRoute warm_route = out;
  evaluate(inst, warm_route);
  if (cand.size() <= o.exact_limit) {
    out.visit = exactLonely(inst, cand);
    out.exact = true;
  } else {
    improveLonely(inst, cand, out.visit, o, out.iterations);
  }
  orderByUrgency(inst, out.visit, o);
  evaluate(inst, out);
  // The warm start's own order by urgency matters only when the answer is worth no more than it.
  if (inst.urgency > 0 && !(out.value > warm_route.value + 1e-9)) {
    orderByUrgency(inst, warm_route.visit, o);
    evaluate(inst, warm_route);
  }
  // The warm start stays unless the answer is better: worth more, or worth as much and scoring
  // higher by the urgency (without one: quicker).
  // Routes that only reorder the same visits often tie exactly (legs between far super viewpoints
  // are priced by way of the robot, so trips out and back from it sum the same in any order), and
  // a tie broken another way at each replan turned a robot back and forth between two scans. (The
  // exact answer and the search are never worth less; that half is a guard.)
  const bool tied = out.value >= warm_route.value - 1e-9;
  const bool better = out.value > warm_route.value + 1e-9 ||
                      (tied && (inst.urgency > 0 ? out.score > warm_route.score + 1e-9 : out.time < warm_route.time - 1e-9));
  if (!better) {
    warm_route.exact = out.exact;
    warm_route.iterations = out.iterations;
    out = warm_route;
  }
  return out;
}

}  // namespace mmm::plan
