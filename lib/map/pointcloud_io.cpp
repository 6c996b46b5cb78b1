// Point clouds (read by pcd_reader.cpp and ply_reader.cpp) voxelised into a ground-truth world;
// plus the small binary PCD and PLY writers of mmm-world.
#include <algorithm>
#include <charconv>
#include <cmath>

#include "core/error.hpp"
#include "map/detail.hpp"

namespace mmm::map::detail {

bool parseCloudNumber(std::string_view t, int size, double& v) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);  // (from_chars takes no plus sign)
  if (t.empty()) return false;
  // A float field straight to float: through double it would be rounded twice, and could differ from
  // what other readers make of the text by one unit in the last place.
  std::from_chars_result r;
  if (size == 4) {
    float f = 0;
    r = std::from_chars(t.data(), t.data() + t.size(), f);
    v = f;
  } else {
    r = std::from_chars(t.data(), t.data() + t.size(), v);
  }
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

std::string_view nextCloudToken(ByteSpan text, std::size_t& at) {
  const char* s = reinterpret_cast<const char*>(text.data());
  auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (at < text.size() && space(s[at])) ++at;
  const std::size_t start = at;
  while (at < text.size() && !space(s[at])) ++at;
  return std::string_view(s + start, at - start);
}

void keepPoint(const Vec3& v, std::vector<Eigen::Vector3f>& pts, MapInfo& info) {
  if (!v.allFinite() || v.cwiseAbs().maxCoeff() > 1e7) {
    ++info.nan_points;
    return;
  }
  pts.push_back(v.cast<float>());
  info.bounds.extend(v);
}

std::vector<Eigen::Vector3f> readPointCloud(ByteSpan bytes, const std::string& name, MapFormat f, MapInfo& info) {
  return f == MapFormat::pcd ? readPcd(bytes, name, info) : readPly(bytes, name, info);
}

VoxelGrid gridFromPoints(const std::vector<Eigen::Vector3f>& pts, const std::string& name, const MapLoadOptions& o) {
  if (pts.empty()) throw DataError(name, "the cloud has no finite points");
  if (!(o.resolution > 0) || !std::isfinite(o.resolution)) throw UsageError("--resolution must be a positive number");
  const double res = o.resolution;
  Eigen::Array3d lo = Eigen::Array3d::Constant(1e300), hi = Eigen::Array3d::Constant(-1e300);
  for (const auto& p : pts) {
    lo = lo.min(p.cast<double>().array());
    hi = hi.max(p.cast<double>().array());
  }
  const Eigen::Array3d first = (lo / res).floor(), last = (hi / res).floor();
  const Eigen::Array3d dims_d = last - first + 1;
  checkVoxelBudget(name, dims_d.prod(), res, o, "; use a coarser --resolution");
  const Vec3 origin = (first * res).matrix();
  VoxelGrid grid(origin, res, dims_d.cast<int>().matrix(), Occupancy::free);
  for (const auto& p : pts) {
    Index3 i = grid.indexOf(p.cast<double>());
    i = i.cwiseMax(Index3::Zero()).cwiseMin(grid.dims() - Index3::Ones());  // float rounding at the far faces
    grid.set(i, Occupancy::occupied);
  }
  grid.inflate(o.inflate);
  return grid;
}

}  // namespace mmm::map::detail

namespace mmm::map {

std::vector<Eigen::Vector3f> occupiedCentres(const VoxelGrid& grid) {
  std::vector<Eigen::Vector3f> out;
  Index3 i;
  for (i.z() = 0; i.z() < grid.dims().z(); ++i.z())
    for (i.y() = 0; i.y() < grid.dims().y(); ++i.y())
      for (i.x() = 0; i.x() < grid.dims().x(); ++i.x())
        if (grid.cells()[grid.linear(i)] == std::uint8_t(Occupancy::occupied)) out.push_back(grid.centre(i).cast<float>());
  return out;
}

Bytes writePcdBinary(const std::vector<Eigen::Vector3f>& points, const std::string& comment) {
  std::string h = "# .PCD v0.7 - Point Cloud Data file format\n";
  if (!comment.empty()) h += "# " + comment + "\n";
  const std::string n = std::to_string(points.size());
  h += "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + n +
       "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + n + "\nDATA binary\n";
  Bytes out(h.begin(), h.end());
  ByteWriter w(out);
  for (const auto& p : points)
    for (int a = 0; a < 3; ++a) w.put(p[a]);
  return out;
}

Bytes writePlyPoints(const std::vector<Eigen::Vector3f>& points, const std::string& comment) {
  std::string h = "ply\nformat binary_little_endian 1.0\n";
  if (!comment.empty()) h += "comment " + comment + "\n";
  h += "element vertex " + std::to_string(points.size()) + "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  Bytes out(h.begin(), h.end());
  ByteWriter w(out);
  for (const auto& p : points)
    for (int a = 0; a < 3; ++a) w.put(p[a]);
  return out;
}

}  // namespace mmm::map
