// OctoMap backend: .bt and .ot through liboctomap, after our own structural check of the stream
// (OctoMap's readers trust the file: a corrupted stream can make them recurse without bound or
// read past the end), and a direct .bt writer from the voxel grid.
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <iostream>
#include <istream>
#include <memory>
#include <streambuf>

#include "core/error.hpp"
#include "map/detail.hpp"

namespace mmm::map::detail {
namespace {

constexpr int kTreeDepth = 16;
constexpr std::uint32_t kKeyCentre = 32768;  // OctoMap's tree_max_val for depth 16
const std::string kBinaryHeader = "# Octomap OcTree binary file";
const std::string kFullHeader = "# Octomap OcTree file";

// An istream over bytes we already hold, without copying them.
struct SpanBuf : std::streambuf {
  explicit SpanBuf(ByteSpan b) {
    char* p = const_cast<char*>(reinterpret_cast<const char*>(b.data()));
    setg(p, p, p + b.size());
  }
};

struct TreeHeader {
  std::string id;
  std::uint64_t size = 0;
  double res = 0.0;
  std::size_t data_offset = 0;
};

// Same grammar as OctoMap's AbstractOcTree::readHeader: whitespace-separated keywords, '#' comments
// to the end of the line, header ends after the line holding "data".
TreeHeader parseHeader(ByteSpan b, const std::string& name, const std::string& first_line) {
  auto fail = [&](std::size_t at, const std::string& what) -> void { throw DataError(name, at, what); };
  if (b.size() < first_line.size() || std::memcmp(b.data(), first_line.data(), first_line.size()) != 0)
    fail(0, "not an OctoMap file: the first line must be '" + first_line + "'");
  std::size_t p = 0;
  while (p < b.size() && b[p] != '\n') ++p;
  TreeHeader h;
  bool have_id = false, have_size = false, have_res = false;
  auto token = [&]() -> std::pair<std::string, std::size_t> {
    while (p < b.size() && std::isspace(b[p])) ++p;
    const std::size_t start = p;
    while (p < b.size() && !std::isspace(b[p])) ++p;
    return {std::string(reinterpret_cast<const char*>(b.data()) + start, p - start), start};
  };
  auto skipLine = [&]() {
    while (p < b.size() && b[p] != '\n') ++p;
    if (p < b.size()) ++p;
  };
  for (;;) {
    auto [tok, at] = token();
    if (tok.empty()) fail(b.size(), "truncated: OctoMap header has no 'data' line");
    if (tok == "data") {
      skipLine();
      h.data_offset = p;
      break;
    }
    if (tok[0] == '#') {
      skipLine();
    } else if (tok == "id") {
      h.id = token().first;
      have_id = true;
    } else if (tok == "size") {
      auto [v, vat] = token();
      auto r = std::from_chars(v.data(), v.data() + v.size(), h.size);
      if (r.ec != std::errc() || r.ptr != v.data() + v.size()) fail(vat, "OctoMap header: size '" + v + "' is not a count");
      have_size = true;
    } else if (tok == "res") {
      auto [v, vat] = token();
      char* end = nullptr;
      h.res = std::strtod(v.c_str(), &end);
      if (v.empty() || end != v.c_str() + v.size() || !std::isfinite(h.res) || h.res <= 0 || h.res > 100)
        fail(vat, "OctoMap header: resolution '" + v + "' is not a positive number");
      have_res = true;
    } else {
      skipLine();  // OctoMap skips unknown keywords with a warning
    }
  }
  if (!have_id || !have_size || !have_res) fail(h.data_offset, "OctoMap header lacks id, size or res");
  return h;
}

// Walks the binary stream: 2 bytes per inner node, 2 bits per child (00 unknown, 01 occupied,
// 10 free, 11 inner). Returns the node count; throws at the first byte that cannot be right.
std::uint64_t checkBinaryNode(ByteSpan b, std::size_t& p, int depth, const std::string& name) {
  if (p + 2 > b.size()) throw DataError(name, b.size(), "truncated: OctoMap data ends inside a node");
  const std::uint16_t bits = std::uint16_t(b[p] | (b[p + 1] << 8));
  const std::size_t at = p;
  p += 2;
  std::uint64_t nodes = 0;
  for (int i = 0; i < 8; ++i) {
    const unsigned code = (bits >> (2 * i)) & 3u;
    if (code == 0) continue;
    ++nodes;
    if (code == 3) {
      if (depth + 1 >= kTreeDepth) throw DataError(name, at, "OctoMap node deeper than the tree's 16 levels");
      nodes += checkBinaryNode(b, p, depth + 1, name);
    }
  }
  return nodes;
}

// Full (.ot) stream: per node a float log-odds value and a byte of child-exists bits.
std::uint64_t checkFullNode(ByteSpan b, std::size_t& p, int depth, const std::string& name) {
  if (p + 5 > b.size()) throw DataError(name, b.size(), "truncated: OctoMap data ends inside a node");
  float v;
  std::memcpy(&v, b.data() + p, 4);
  if (!std::isfinite(v)) throw DataError(name, p, "OctoMap node value is not a finite number");
  const std::uint8_t children = b[p + 4];
  const std::size_t at = p + 4;
  p += 5;
  std::uint64_t nodes = 1;
  if (children != 0 && depth >= kTreeDepth) throw DataError(name, at, "OctoMap node deeper than the tree's 16 levels");
  for (int i = 0; i < 8; ++i)
    if (children & (1u << i)) nodes += checkFullNode(b, p, depth + 1, name);
  return nodes;
}

std::unique_ptr<octomap::OcTree> readTree(ByteSpan b, const std::string& name, bool binary) {
  const TreeHeader h = parseHeader(b, name, binary ? kBinaryHeader : kFullHeader);
  std::size_t p = h.data_offset;
  std::uint64_t nodes = 0;
  if (h.size > 0) nodes = binary ? 1 + checkBinaryNode(b, p, 0, name) : checkFullNode(b, p, 0, name);
  if (nodes != h.size)
    throw DataError(name, h.data_offset, "OctoMap header declares " + std::to_string(h.size) + " nodes, the data holds " +
                                             std::to_string(nodes));
  if (!binary && h.id != "OcTree")
    throw DataError(name, 0, "OctoMap tree type '" + h.id + "' is not supported (only OcTree)");
  SpanBuf buf(b);
  std::istream in(&buf);
  // liboctomap announces what it reads on std::cout and std::cerr; stdout carries our data, and
  // the stream was checked above, so its messages would only repeat ours.
  struct Mute {
    std::streambuf* out = std::cout.rdbuf(nullptr);
    std::streambuf* err = std::cerr.rdbuf(nullptr);
    ~Mute() {
      std::cout.rdbuf(out);
      std::cout.clear();
      std::cerr.rdbuf(err);
      std::cerr.clear();
    }
  } mute;
  std::unique_ptr<octomap::OcTree> tree;
  if (binary) {
    tree = std::make_unique<octomap::OcTree>(h.res);
    if (!tree->readBinary(in)) throw DataError(name, "OctoMap could not read the binary tree");
  } else {
    std::unique_ptr<octomap::AbstractOcTree> t(octomap::AbstractOcTree::read(in));
    auto* oc = dynamic_cast<octomap::OcTree*>(t.get());
    if (!oc) throw DataError(name, "OctoMap could not read the tree");
    t.release();
    tree.reset(oc);
  }
  return tree;
}

VoxelGrid gridFromTree(const octomap::OcTree& tree, const std::string& name, const MapLoadOptions& o) {
  if (tree.getNumLeafNodes() == 0) throw DataError(name, "the map has no known voxels");
  const double res = tree.getResolution();
  double x0, y0, z0, x1, y1, z1;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  const Vec3 lo(std::round(x0 / res) * res, std::round(y0 / res) * res, std::round(z0 / res) * res);
  const Index3 dims(int(std::lround((x1 - x0) / res)), int(std::lround((y1 - y0) / res)), int(std::lround((z1 - z0) / res)));
  checkVoxelBudget(name, double(dims.x()) * dims.y() * dims.z(), res, o);
  VoxelGrid grid(lo, res, dims, Occupancy::unknown);
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const double size = it.getSize();
    const int n = int(std::lround(size / res));
    const Index3 first(int(std::lround((it.getX() - size / 2 - lo.x()) / res)),
                       int(std::lround((it.getY() - size / 2 - lo.y()) / res)),
                       int(std::lround((it.getZ() - size / 2 - lo.z()) / res)));
    const std::uint8_t s = std::uint8_t(tree.isNodeOccupied(*it) ? Occupancy::occupied : Occupancy::free);
    auto& cells = grid.cells();
    for (int z = std::max(0, first.z()); z < std::min(dims.z(), first.z() + n); ++z)
      for (int y = std::max(0, first.y()); y < std::min(dims.y(), first.y() + n); ++y) {
        const int xa = std::max(0, first.x()), xb = std::min(dims.x(), first.x() + n);
        if (xa >= xb) continue;
        const std::size_t row = grid.linear(Index3(xa, y, z));
        std::memset(cells.data() + row, s, std::size_t(xb - xa));
      }
  }
  return grid;
}

// Decodes a checked binary stream straight into voxels, without building OctoMap's tree: `leaf`
// is called with the minimum key and the size (in voxels) of every free or occupied leaf.
template <class Leaf>
void walkBinary(ByteSpan b, std::size_t& p, int depth, std::array<std::uint32_t, 3> base, Leaf&& leaf) {
  const std::uint16_t bits = std::uint16_t(b[p] | (b[p + 1] << 8));
  p += 2;
  const std::uint32_t half = 1u << (kTreeDepth - depth - 1);
  for (int i = 0; i < 8; ++i) {
    const unsigned code = (bits >> (2 * i)) & 3u;
    if (code == 0) continue;
    const std::array<std::uint32_t, 3> child = {base[0] + ((i & 1) ? half : 0), base[1] + ((i & 2) ? half : 0),
                                                base[2] + ((i & 4) ? half : 0)};
    if (code == 3) walkBinary(b, p, depth + 1, child, leaf);
    else leaf(child, half, code == 2 ? Occupancy::occupied : Occupancy::free);
  }
}

VoxelGrid gridFromBinary(ByteSpan b, const std::string& name, const MapLoadOptions& o) {
  const TreeHeader h = parseHeader(b, name, kBinaryHeader);
  std::size_t p = h.data_offset;
  const std::uint64_t nodes = h.size > 0 ? 1 + checkBinaryNode(b, p, 0, name) : 0;
  if (nodes != h.size)
    throw DataError(name, h.data_offset, "OctoMap header declares " + std::to_string(h.size) + " nodes, the data holds " +
                                             std::to_string(nodes));
  if (nodes == 0) throw DataError(name, "the map has no known voxels");
  // First pass: the box of known leaves, in keys.
  std::array<std::uint32_t, 3> lo{~0u, ~0u, ~0u}, hi{0, 0, 0};
  p = h.data_offset;
  walkBinary(b, p, 0, {0, 0, 0}, [&](const std::array<std::uint32_t, 3>& k, std::uint32_t n, Occupancy) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], k[a]);
      hi[a] = std::max(hi[a], k[a] + n);
    }
  });
  if (lo[0] > hi[0]) throw DataError(name, "the map has no known voxels");
  const Index3 dims(int(hi[0] - lo[0]), int(hi[1] - lo[1]), int(hi[2] - lo[2]));
  const double res = h.res;
  checkVoxelBudget(name, double(dims.x()) * dims.y() * dims.z(), res, o);
  const Vec3 origin((double(lo[0]) - kKeyCentre) * res, (double(lo[1]) - kKeyCentre) * res,
                    (double(lo[2]) - kKeyCentre) * res);
  VoxelGrid grid(origin, res, dims, Occupancy::unknown);
  auto& cells = grid.cells();
  // Second pass: fill each leaf's block, a row at a time.
  p = h.data_offset;
  walkBinary(b, p, 0, {0, 0, 0}, [&](const std::array<std::uint32_t, 3>& k, std::uint32_t n, Occupancy s) {
    const int x0 = int(k[0] - lo[0]);
    for (std::uint32_t z = k[2] - lo[2]; z < k[2] - lo[2] + n; ++z)
      for (std::uint32_t y = k[1] - lo[1]; y < k[1] - lo[1] + n; ++y)
        std::memset(cells.data() + grid.linear(Index3(x0, int(y), int(z))), int(s), n);
  });
  return grid;
}

}  // namespace

VoxelGrid gridFromOctomap(ByteSpan bytes, const std::string& name, bool binary, const MapLoadOptions& o) {
  VoxelGrid g = binary ? gridFromBinary(bytes, name, o) : gridFromTree(*readTree(bytes, name, binary), name, o);
  g.inflate(o.inflate);
  return g;
}

MapInfo describeOctomap(ByteSpan bytes, const std::string& name, bool binary, const MapLoadOptions& o) {
  auto tree = readTree(bytes, name, binary);
  MapInfo info;
  info.format = binary ? MapFormat::octomap_binary : MapFormat::octomap_full;
  info.encoding = tree->getTreeType();
  info.resolution = tree->getResolution();
  info.nodes = tree->size();
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it)
    (tree->isNodeOccupied(*it) ? info.occupied_leaves : info.free_leaves)++;
  if (info.occupied_leaves + info.free_leaves > 0) {
    double x0, y0, z0, x1, y1, z1;
    tree->getMetricMin(x0, y0, z0);
    tree->getMetricMax(x1, y1, z1);
    // Node bounds lie on the voxel lattice: snap away the rounding of OctoMap's key arithmetic.
    const double r = info.resolution;
    auto snap = [r](double v) { return std::round(std::round(v / r) * r * 1e9) / 1e9; };
    info.bounds.min = Vec3(snap(x0), snap(y0), snap(z0));
    info.bounds.max = Vec3(snap(x1), snap(y1), snap(z1));
    const VoxelGrid g = gridFromTree(*tree, name, o);  // (the caller's voxel budget, as loadMap's)
    info.voxels_occupied = g.count(Occupancy::occupied);
    info.voxels_free = g.count(Occupancy::free);
  }
  return info;
}

}  // namespace mmm::map::detail

namespace mmm::map {
namespace {

// Per level of the octree, the state of every aligned block of 2^L voxels the grid touches:
// 0 unknown (absent), 1 occupied, 2 free (uniform leaves), 3 mixed (an inner node).
struct Pyramid {
  struct Level {
    Index3 first, dims;  // block indices (keys >> L) covered
    std::vector<std::uint8_t> s;
    std::uint8_t at(const Index3& c) const {
      const Index3 i = c - first;
      if ((i.array() < 0).any() || (i.array() >= dims.array()).any()) return 0;
      return s[std::size_t(i.x()) + std::size_t(dims.x()) * (std::size_t(i.y()) + std::size_t(dims.y()) * i.z())];
    }
  };
  std::vector<Level> levels;  // 0 = voxels ... 16 = root
};

std::uint8_t code(Occupancy o) { return o == Occupancy::occupied ? 1 : o == Occupancy::free ? 2 : 0; }

void writeNode(const Pyramid& py, int level, const Index3& c, Bytes& out, std::uint64_t& nodes) {
  const auto& child_level = py.levels[level - 1];
  std::uint16_t bits = 0;
  std::uint8_t states[8];
  for (int i = 0; i < 8; ++i) {
    const Index3 cc(2 * c.x() + (i & 1), 2 * c.y() + ((i >> 1) & 1), 2 * c.z() + ((i >> 2) & 1));
    states[i] = child_level.at(cc);
    // OctoMap's child codes: free 10 (low bit), occupied 01 (high bit), inner 11.
    const unsigned v = states[i] == 2 ? 1u : states[i] == 1 ? 2u : states[i] == 3 ? 3u : 0u;
    bits |= std::uint16_t(v << (2 * i));
    if (states[i] != 0) ++nodes;
  }
  out.push_back(std::uint8_t(bits & 0xff));
  out.push_back(std::uint8_t(bits >> 8));
  for (int i = 0; i < 8; ++i)
    if (states[i] == 3)
      writeNode(py, level - 1, Index3(2 * c.x() + (i & 1), 2 * c.y() + ((i >> 1) & 1), 2 * c.z() + ((i >> 2) & 1)), out,
                nodes);
}

}  // namespace

Bytes writeOctomapBinary(const VoxelGrid& grid) {
  const double res = grid.resolution();
  Index3 key0;
  for (int a = 0; a < 3; ++a) {
    const double k = grid.origin()[a] / res;
    if (std::abs(k - std::round(k)) > 1e-6)
      throw Error(ExitCode::software, "grid origin is not on the OctoMap voxel lattice");
    const long key = std::lround(k) + long(detail::kKeyCentre);
    if (key < 0 || key + grid.dims()[a] > 65536) throw Error(ExitCode::usage, "the world is too large for an OctoMap tree at this resolution");
    key0[a] = int(key);
  }
  Pyramid py;
  py.levels.resize(detail::kTreeDepth + 1);
  {
    auto& l0 = py.levels[0];
    l0.first = key0;
    l0.dims = grid.dims();
    l0.s.resize(grid.voxelCount());
    for (std::size_t i = 0; i < l0.s.size(); ++i) l0.s[i] = code(Occupancy(grid.cells()[i]));
  }
  for (int L = 1; L <= detail::kTreeDepth; ++L) {
    const auto& below = py.levels[L - 1];
    auto& lv = py.levels[L];
    const Index3 last_below = below.first + below.dims - Index3::Ones();
    for (int a = 0; a < 3; ++a) {
      lv.first[a] = below.first[a] >> 1;
      lv.dims[a] = (last_below[a] >> 1) - lv.first[a] + 1;
    }
    lv.s.assign(std::size_t(lv.dims.x()) * lv.dims.y() * lv.dims.z(), 0);
    Index3 c;
    std::size_t n = 0;
    for (c.z() = lv.first.z(); c.z() < lv.first.z() + lv.dims.z(); ++c.z())
      for (c.y() = lv.first.y(); c.y() < lv.first.y() + lv.dims.y(); ++c.y())
        for (c.x() = lv.first.x(); c.x() < lv.first.x() + lv.dims.x(); ++c.x(), ++n) {
          std::uint8_t first = below.at(Index3(2 * c.x(), 2 * c.y(), 2 * c.z()));
          bool uniform = first != 3;
          for (int i = 1; i < 8 && uniform; ++i)
            uniform = below.at(Index3(2 * c.x() + (i & 1), 2 * c.y() + ((i >> 1) & 1), 2 * c.z() + ((i >> 2) & 1))) == first;
          lv.s[n] = uniform ? first : 3;
        }
  }
  Bytes data;
  std::uint64_t nodes = 0;
  const std::uint8_t root = py.levels[detail::kTreeDepth].at(Index3::Zero());
  if (root == 3) {
    nodes = 1;
    writeNode(py, detail::kTreeDepth, Index3::Zero(), data, nodes);
  } else if (root != 0) {
    throw Error(ExitCode::software, "a uniform world filling the whole OctoMap key space cannot be written");
  }
  char res_text[32];
  auto r = std::to_chars(res_text, res_text + sizeof res_text, res);
  std::string header = detail::kBinaryHeader + "\n# written by mmm " + MMM_VERSION + "\nid OcTree\nsize " +
                       std::to_string(nodes) + "\nres " + std::string(res_text, r.ptr) + "\ndata\n";
  Bytes out(header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

}  // namespace mmm::map
