#include "map/flood_free.hpp"

#include <cstring>

namespace mmm::map {

std::vector<std::uint8_t> floodFree(const VoxelGrid& g, const Index3& seed, std::size_t* count) {
  std::vector<std::uint8_t> seen(g.voxelCount(), 0);
  std::size_t n = 0;
  if (g.at(seed) == Occupancy::free) {
    const std::size_t nx = std::size_t(g.dims().x()), ny = std::size_t(g.dims().y()), nz = std::size_t(g.dims().z());
    const std::uint8_t* cells = g.cells().data();
    std::uint8_t* mark = seen.data();
    auto open = [&](std::size_t l) { return cells[l] == std::uint8_t(Occupancy::free) && !mark[l]; };
    // Each entry starts a run of open voxels in its row (or has been filled since it was pushed).
    std::vector<std::size_t> todo{g.linear(seed)};
    while (!todo.empty()) {
      const std::size_t l = todo.back();
      todo.pop_back();
      if (!open(l)) continue;
      const std::size_t row = l / nx, start = row * nx;  // row = y + ny * z
      std::size_t a = l - start, b = a;
      while (a > 0 && open(start + a - 1)) --a;
      while (b + 1 < nx && open(start + b + 1)) ++b;
      std::memset(mark + start + a, 1, b - a + 1);
      n += b - a + 1;
      // The four neighbouring rows: one entry for each run of open voxels beside [a, b].
      auto scan = [&](std::size_t other) {
        const std::size_t s = other * nx;
        bool in_run = false;
        for (std::size_t x = a; x <= b; ++x) {
          const bool o = open(s + x);
          if (o && !in_run) todo.push_back(s + x);
          in_run = o;
        }
      };
      const std::size_t y = row % ny, z = row / ny;
      if (y > 0) scan(row - 1);
      if (y + 1 < ny) scan(row + 1);
      if (z > 0) scan(row - ny);
      if (z + 1 < nz) scan(row + ny);
    }
  }
  if (count) *count = n;
  return seen;
}

}  // namespace mmm::map
