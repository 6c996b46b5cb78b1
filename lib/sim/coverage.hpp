#pragma once
// What the team knows of the ground truth (mmm-sim's metrics, DESIGN.md section 5): the reachable
// free space of the world, sampled on coarse cells, and which robots' sensors each cell entered.
//
// A cell counts (is "reachable free") when its centre voxel is free, 6-connected to the start
// through free voxels, inside the sensed height band, and at least `clearance` from every occupied
// or unknown voxel: polytopes end a margin short of every surface (mmm-star's --margin), so the
// thin layer along walls, floor and ceiling is never inside one and is not asked for.
// A cell is known when its centre lies inside a polytope some robot sensed.
#include <cstdint>
#include <functional>
#include <vector>

#include "core/geometry.hpp"
#include "map/voxel_grid.hpp"

namespace mmm::sim {

struct CoverageOptions {
  double cell = 0.5;       // metres, edge of a cell
  double clearance = 0.3;  // metres from the nearest occupied or unknown voxel
  double z_min = 0, z_max = 2;  // the sensed height band
};

class CoverageGrid {
 public:
  CoverageGrid(const map::VoxelGrid& truth, const Vec3& start, const CoverageOptions& o);

  std::size_t reachableCells() const { return reachable_; }
  // Marks the cells inside `contains` within `box` as seen by robot `robot` (0..63). `known`, when
  // given, says whether the robot's library held a point before this scan (its own earlier scans or
  // what it merged): a cell the robot sees first while its library lacks it, it explores; one it
  // sees again through space it already held, it only re-senses.
  void markSeen(const Box3& box, std::uint32_t robot, const std::function<bool(const Vec3&)>& contains,
                const std::function<bool(const Vec3&)>& known = {});
  // Known share of the reachable cells, 0..1.
  double coverage() const { return reachable_ ? double(known_) / double(reachable_) : 1.0; }
  // Of the known cells, the share seen by two robots or more.
  double repeatedShare() const { return known_ ? double(repeated_) / double(known_) : 0.0; }
  // Of the known cells, the share two robots or more explored: saw while their libraries lacked it
  // (without `known` in markSeen, every first sight by a robot counts as exploring).
  double reexploredShare() const { return known_ ? double(reexplored_) / double(known_) : 0.0; }
  std::size_t knownCells() const { return known_; }

  // The floor plan (mmm-render's picture): per column (i, j) of cells, row-major from the lowest
  // corner (index i + width * j), 0 when no cell of the column is reachable free, 255 when none of
  // its reachable cells is known yet, else 1 + the robot that first saw the column's lowest known cell.
  std::vector<std::uint8_t> floorPlan() const;
  int width() const { return dims_.x(); }
  int height() const { return dims_.y(); }
  Vec3 origin() const { return origin_; }
  double cell() const { return cell_; }

 private:
  Vec3 origin_;
  double cell_ = 0.5;
  Eigen::Vector3i dims_;
  std::vector<std::uint8_t> counted_;  // per cell: 1 when reachable free
  std::vector<std::uint64_t> seen_;    // per cell: a bit per robot
  std::vector<std::uint64_t> explored_;  // per cell: a bit per robot that saw it while its library lacked it
  std::vector<std::uint8_t> first_;    // per cell: 1 + the robot that saw it first, 0 for none
  std::size_t reachable_ = 0, known_ = 0, repeated_ = 0, reexplored_ = 0;
};

}  // namespace mmm::sim
