// Where mmm-star's time goes: one pose of fr_078_tidyup.bt at the default 2,016 base rays, with
// refinement and safety rounds switched on one by one (10 runs each after one to warm, mean; 20 rounds is
// the default).
// Run: build/release/bench/profile_star [MAP x y z]
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "freespace/cast_polytope.hpp"
#include "freespace/star_convex_polytope.hpp"
#include "map/map_io.hpp"

int main(int argc, char** argv) {
  using namespace mmm;
  const char* data = std::getenv("MMM_DATA_DIR");
  std::string map = argc > 1 ? argv[1]
                             : ((data ? std::filesystem::path(data) : std::filesystem::path(MMM_SOURCE_DIR) / ".." / "shared" / "data") /
                                "fr_078_tidyup.bt").string();
  const Vec3 pose = argc > 4 ? Vec3(std::atof(argv[2]), std::atof(argv[3]), std::atof(argv[4])) : Vec3(-3, 0, 0.5);
  const auto grid = map::loadMap(map);
  freespace::StarOptions o;
  for (int rounds : {0, 1, 2, 3, 20})
    for (int depth : {0, 5}) {
      o.safety_rounds = rounds;
      o.refine_depth = depth;
      freespace::CastStats st;
      freespace::StarConvexPolytope P;
      freespace::castPolytope(grid, map, pose, 0, o, {}, &st, &P);  // warm: caches, the probe sets' memory
      auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < 10; ++k) freespace::castPolytope(grid, map, pose, 0, o, {}, &st, &P);
      const double total = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 10;
      t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < 10; ++k) freespace::buildPolytope(P.record);
      const double hull = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 10;
      std::cout << "safety rounds " << rounds << ", refine depth " << depth << ": " << total << " ms, one hull " << hull
                << " ms, rays " << P.record.rayCount() << ", voxel steps " << st.voxel_steps << ", facets " << P.facets.size()
                << ", hull builds " << st.hull_builds << ", growths " << st.hull_growths
                << ", facet probes " << st.facet_probes << ", looks " << st.facet_looks << "\n";
    }
}
