#include "frontier/frontier_rule.hpp"

#include <cmath>

namespace mmm::frontier {

Vec3 inwardNormal(const freespace::StarConvexPolytope& p, const std::array<std::uint32_t, 3>& f) {
  const Vec3& a = p.vertices[f[0]];
  Vec3 n = (p.vertices[f[1]] - a).cross(p.vertices[f[2]] - a);
  const double len = n.norm();
  if (len == 0) return Vec3::Zero();
  n /= len;
  const Vec3 c = (a + p.vertices[f[1]] + p.vertices[f[2]]) / 3.0;
  return n.dot(p.origin - c) >= 0 ? n : Vec3(-n);
}

std::vector<FacetKind> classifyFacets(const freespace::StarConvexPolytope& p, const FrontierRule& rule) {
  std::vector<FacetKind> out;
  out.reserve(p.facets.size());
  const double cos_steep = std::cos(rule.steep_angle * M_PI / 180.0);
  // A facet touches the robot when a vertex lies at its position: the origin vertex, or the end of
  // a ray cut to zero length (the robot closer than --margin to a surface), whose facets often have
  // no area (no normal).
  auto atRobot = [&](std::uint32_t v) { return p.vertices[v] == p.origin; };
  for (const auto& f : p.facets) {
    if (atRobot(f[0]) || atRobot(f[1]) || atRobot(f[2])) {
      out.push_back(FacetKind::touches_robot);
      continue;
    }
    const Vec3 &a = p.vertices[f[0]], &b = p.vertices[f[1]], &c = p.vertices[f[2]];
    const Vec3 centre = (a + b + c) / 3.0;
    if (rule.region && !rule.region->contains(centre)) {
      out.push_back(FacetKind::outside_region);
      continue;
    }
    const Vec3 n = inwardNormal(p, f);
    if (n == Vec3::Zero()) {
      // Three vertices on one line: no area, no side to explore. (Its normal would be no unit vector.)
      out.push_back(FacetKind::surface);
      continue;
    }
    if (std::abs(n.z()) > rule.cap_abs_nz) {
      out.push_back(FacetKind::cap);
      continue;
    }
    const bool free_vertex = !p.obstacle[f[0]] || !p.obstacle[f[1]] || !p.obstacle[f[2]];
    const double longest = std::max({(a - b).norm(), (b - c).norm(), (c - a).norm()});
    const Vec3 ray = centre - p.origin;
    const bool edge_on = ray.norm() > 0 && std::abs(n.dot(ray.normalized())) < cos_steep;
    out.push_back(free_vertex || longest > rule.d_thr || edge_on ? FacetKind::frontier : FacetKind::surface);
  }
  return out;
}

}  // namespace mmm::frontier
