// Qhull backend of convexHullFacets: quickhull in C, triangulated output ('Qt').
#include <libqhull_r/qhull_ra.h>

#include <cstdio>
#include <stdexcept>

#include "freespace/convex_hull.hpp"

namespace mmm::freespace {

std::vector<std::array<std::uint32_t, 3>> convexHullFacetsQhull(const std::vector<Vec3>& points) {
  std::vector<std::array<std::uint32_t, 3>> out;
  if (points.size() < 4) return out;
  std::vector<coordT> coords(points.size() * 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int a = 0; a < 3; ++a) coords[3 * i + a] = points[i][a];
  qhT qh_qh;
  qhT* qh = &qh_qh;
  QHULL_LIB_CHECK
  qh_zero(qh, stderr);
  static char options[] = "qhull Qt";
  // Qhull reports degenerate input (all points in a plane) by its exit code; we report it ourselves.
  FILE* quiet = std::fopen("/dev/null", "w");
  const int code = qh_new_qhull(qh, 3, int(points.size()), coords.data(), False, options, nullptr, quiet);
  if (code == 0) {
    facetT* facet;
    FORALLfacets {
      if (qh_setsize(qh, facet->vertices) != 3) continue;
      std::array<std::uint32_t, 3> t;
      int k = 0;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) t[k++] = std::uint32_t(qh_pointid(qh, vertex->point));
      // Qhull's own orientation, as its OFF writer uses it: consistent even for the zero-area
      // triangles 'Qt' can make of a merged facet, where a geometric test has no sign.
      if (facet->toporient ^ qh_ORIENTclock) std::swap(t[1], t[2]);
      out.push_back(t);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (quiet) std::fclose(quiet);
  return out;
}

}  // namespace mmm::freespace
