// Point-cloud backend: PCD (ascii, binary, binary_compressed) and PLY through PCL's readers,
// voxelised into a ground-truth world; plus the small binary PCD and PLY writers of mmm-world.
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>
#include <cstring>
#include <optional>
#include <set>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "map/detail.hpp"

namespace mmm::map::detail {
namespace {

struct FieldRef {
  std::uint32_t offset = 0;
  std::uint8_t type = 0;
};

// A float field of that name that lies inside the point (PCL takes a field's type from TYPE, its
// width from SIZE, and assumes F when TYPE is missing: a "SIZE 1" float would be read past the point).
std::optional<FieldRef> field(const pcl::PCLPointCloud2& c, const char* name) {
  for (const auto& f : c.fields)
    if (f.name == name && f.count >= 1 &&
        (f.datatype == pcl::PCLPointField::FLOAT32 || f.datatype == pcl::PCLPointField::FLOAT64) &&
        std::uint64_t(f.offset) + (f.datatype == pcl::PCLPointField::FLOAT32 ? 4 : 8) <= c.point_step)
      return FieldRef{f.offset, f.datatype};
  return std::nullopt;
}

double readField(const std::uint8_t* p, const FieldRef& f) {
  if (f.type == pcl::PCLPointField::FLOAT32) {
    float v;
    std::memcpy(&v, p + f.offset, 4);
    return v;
  }
  double v;
  std::memcpy(&v, p + f.offset, 8);
  return v;
}

std::string plyFormatLine(ByteSpan b) {
  const std::string head(reinterpret_cast<const char*>(b.data()), std::min<std::size_t>(b.size(), 4096));
  const auto at = head.find("\nformat ");
  if (at == std::string::npos) return "";
  const auto end = head.find_first_of("\r\n", at + 1);
  return head.substr(at + 8, end == std::string::npos ? std::string::npos : end - at - 8);
}

// PCL's PLY reader trusts each element's declared count as well (it allocates count x the vertex size
// in its end_header callback: 48 GB for a 400-byte file). The header is read here first: every
// element's count and properties, the least number of bytes its records can take (binary: the scalar
// sizes and each list's count; ascii: two characters a value), against the bytes after end_header.
void checkPlyHeader(ByteSpan b, const std::string& name) {
  const std::string text(reinterpret_cast<const char*>(b.data()), std::min<std::size_t>(b.size(), 1 << 16));
  auto scalarSize = [](const std::string& t) -> int {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
  };
  std::size_t p = 0;
  std::string format;
  struct Element {
    std::uint64_t count = 0, min_bytes = 0, values = 0;
  };
  std::vector<Element> elements;
  for (bool end = false; !end;) {
    const std::size_t eol = text.find('\n', p);
    if (eol == std::string::npos) throw DataError(name, p, "truncated: PLY header has no end_header line");
    std::istringstream line(text.substr(p, eol - p));
    const std::size_t at = p;
    p = eol + 1;
    std::string key;
    if (!(line >> key)) continue;
    if (key == "format") {
      line >> format;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        throw DataError(name, at, "PLY format '" + format.substr(0, 32) + "' is not ascii or binary");
    } else if (key == "element") {
      std::string element, count;
      line >> element >> count;
      Element e;
      auto r = std::from_chars(count.data(), count.data() + count.size(), e.count);
      if (r.ec != std::errc() || r.ptr != count.data() + count.size() || e.count > (std::uint64_t(1) << 28))
        throw DataError(name, at, "PLY element '" + element.substr(0, 32) + "': count '" + count.substr(0, 32) +
                                      "' is not a count or more than the limit of 2^28");
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) throw DataError(name, at, "PLY property before any element");
      std::string type;
      line >> type;
      if (type == "list") {
        std::string count_type, item_type;
        line >> count_type >> item_type;
        if (!scalarSize(count_type) || !scalarSize(item_type))
          throw DataError(name, at, "PLY list property of unknown types '" + count_type.substr(0, 16) + "', '" + item_type.substr(0, 16) + "'");
        elements.back().min_bytes += scalarSize(count_type);
      } else {
        if (!scalarSize(type)) throw DataError(name, at, "PLY property of unknown type '" + type.substr(0, 32) + "'");
        elements.back().min_bytes += scalarSize(type);
      }
      ++elements.back().values;
    } else if (key == "end_header") {
      end = true;
    } else if (key != "ply" && key != "comment" && key != "obj_info") {
      throw DataError(name, at, "PLY header: unknown line '" + key.substr(0, 32) + "'");
    }
  }
  if (format.empty()) throw DataError(name, "PLY header has no format line");
  const std::uint64_t left = b.size() - std::min<std::uint64_t>(b.size(), p);
  std::uint64_t need = 0;
  for (const auto& e : elements) need += e.count * (format == "ascii" ? 2 * e.values : e.min_bytes);
  if (need > left + 1)
    throw DataError(name, p, "truncated: the PLY header declares records of at least " + std::to_string(need) + " bytes, " +
                                 std::to_string(left) + " present");
}

// PCL trusts the header's point count: its readHeader already allocates what WIDTH x HEIGHT
// declares (40 s and gigabytes for a 100-byte file). So the header is read here first and the
// declared size checked against the bytes actually present before PCL sees the file.
void checkPcdHeader(ByteSpan b, const std::string& name) {
  const std::string text(reinterpret_cast<const char*>(b.data()), std::min<std::size_t>(b.size(), 1 << 16));
  std::size_t p = 0;
  std::vector<std::string> fields;
  std::vector<std::uint64_t> sizes, counts;
  std::vector<char> types;
  std::uint64_t width = 0, height = 1, points = 0;
  bool have_points = false, have_width = false;
  std::set<std::string> seen;
  std::string data;
  std::size_t data_at = 0;
  auto numbers = [&](std::istringstream& in, std::vector<std::uint64_t>& out, std::size_t at) {
    std::string tok;
    while (in >> tok) {
      std::uint64_t v = 0;
      auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size() || v > (1u << 20))
        throw DataError(name, at, "PCD header: '" + tok + "' is not a valid count");
      out.push_back(v);
    }
  };
  while (data.empty()) {
    const std::size_t end = text.find('\n', p);
    if (end == std::string::npos) throw DataError(name, p, "truncated: PCD header has no DATA line");
    std::string content = text.substr(p, end - p);
    const std::size_t at = p;
    p = end + 1;
    if (!content.empty() && content.back() == '\r') content.pop_back();
    std::istringstream line(content);
    std::string key;
    if (!(line >> key) || key[0] == '#') continue;
    // PCL splits lines on other characters than we do (a '\r' inside a line, for one) and then reads
    // another header than this check did: refuse control characters, and keys given twice.
    if (std::any_of(content.begin(), content.end(), [](char c) { return (unsigned char)c < 0x20 && c != '\t'; }))
      throw DataError(name, at, "PCD header: control character in the " + key.substr(0, 32) + " line");
    if (!seen.insert(key).second) throw DataError(name, at, "PCD header: " + key.substr(0, 32) + " given twice");
    if (key == "FIELDS") {
      std::string f;
      while (line >> f) fields.push_back(f);
    } else if (key == "SIZE") {
      numbers(line, sizes, at);
    } else if (key == "COUNT") {
      numbers(line, counts, at);
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::vector<std::uint64_t> v;
      std::string tok;
      line >> tok;
      std::uint64_t x = 0;
      auto r = std::from_chars(tok.data(), tok.data() + tok.size(), x);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) throw DataError(name, at, "PCD header: bad " + key);
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = x;
      have_points |= key == "POINTS";
      have_width |= key == "WIDTH";
    } else if (key == "TYPE") {
      std::string t;
      while (line >> t) {
        if (t != "F" && t != "I" && t != "U") throw DataError(name, at, "PCD header: TYPE '" + t + "' is not F, I or U");
        types.push_back(t[0]);
      }
    } else if (key == "DATA") {
      std::string extra;
      if (!(line >> data) || line >> extra) throw DataError(name, at, "PCD header: DATA takes one word");
      data_at = p;
    } else if (key != "VERSION" && key != "VIEWPOINT") {
      // PCL's reader misreads (and has crashed on) lines it does not know: refuse them here.
      throw DataError(name, at, "PCD header: unknown line '" + key.substr(0, 32) + "'");
    }
  }
  // (PCL reads on without them, and has asked for terabytes.)
  if (!have_width || !have_points) throw DataError(name, "PCD header lacks WIDTH or POINTS");
  if (fields.empty() || sizes.size() != fields.size()) throw DataError(name, "PCD header: FIELDS and SIZE do not match");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (counts.size() != fields.size()) throw DataError(name, "PCD header: FIELDS and COUNT do not match");
  if (!types.empty() && types.size() != fields.size()) throw DataError(name, "PCD header: FIELDS and TYPE do not match");
  for (std::size_t i = 0; i < types.size(); ++i)
    if (types[i] == 'F' ? sizes[i] != 4 && sizes[i] != 8 : sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8)
      throw DataError(name, "PCD header: field '" + fields[i] + "' of TYPE " + types[i] + " cannot have SIZE " + std::to_string(sizes[i]));
  std::uint64_t step = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) step += sizes[i] * counts[i];
  const std::uint64_t n = have_points ? points : width * height;
  if (width > (1u << 28) || height > (1u << 28) || n > (std::uint64_t(1) << 28) || (have_points && points != width * height))
    throw DataError(name, "PCD header declares " + std::to_string(width) + " x " + std::to_string(height) +
                              " points (POINTS " + std::to_string(points) + "): inconsistent or more than the limit");
  if (step == 0 || step > 4096) throw DataError(name, "PCD header: bad point size");
  const std::uint64_t left = b.size() - std::min<std::uint64_t>(b.size(), data_at);
  const std::uint64_t want = n * step;
  if (data == "binary" && want > left)
    throw DataError(name, data_at, "truncated: PCD header declares " + std::to_string(n) + " points (" +
                                       std::to_string(want) + " bytes), " + std::to_string(left) + " present");
  if (data == "binary_compressed") {
    if (left < 8) throw DataError(name, data_at, "truncated: compressed PCD block header missing");
    std::uint32_t packed, unpacked;
    std::memcpy(&packed, b.data() + data_at, 4);
    std::memcpy(&unpacked, b.data() + data_at + 4, 4);
    if (packed > left - 8)
      throw DataError(name, data_at, "truncated: compressed PCD block of " + std::to_string(packed) + " bytes, " +
                                         std::to_string(left - 8) + " present");
    if (unpacked != want)
      throw DataError(name, data_at + 4, "compressed PCD block unpacks to " + std::to_string(unpacked) +
                                             " bytes, the header needs " + std::to_string(want));
  }
  if (data == "ascii" && n * fields.size() * 2 > left + 1)
    throw DataError(name, data_at, "truncated: PCD header declares " + std::to_string(n) + " points, the text is too short");
  if (data != "ascii" && data != "binary" && data != "binary_compressed")
    throw DataError(name, data_at, "PCD DATA '" + data + "' is not ascii, binary or binary_compressed");
}

}  // namespace

std::vector<Eigen::Vector3f> readPointCloud(ByteSpan bytes, const std::string& name, MapFormat f, MapInfo& info) {
  // PCL reads only named files: spool what we hold (stdin or not) into one, with the right suffix.
  TempFile spool(bytes, f == MapFormat::pcd ? ".pcd" : ".ply");
  pcl::PCLPointCloud2 cloud;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  int rc = -1;
  try {
    if (f == MapFormat::pcd) {
      checkPcdHeader(bytes, name);
      pcl::PCDReader reader;
      int data_type = 0;
      unsigned int data_idx = 0;
      if (reader.readHeader(spool.path(), cloud, origin, orientation, version, data_type, data_idx) < 0)
        throw DataError(name, "PCL cannot read the PCD header");
      info.encoding = data_type == 0 ? "ascii" : data_type == 1 ? "binary" : "binary_compressed";
      rc = reader.read(spool.path(), cloud, origin, orientation, version);
    } else {
      checkPlyHeader(bytes, name);
      info.encoding = plyFormatLine(bytes);
      pcl::PLYReader reader;
      rc = reader.read(spool.path(), cloud, origin, orientation, version);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw DataError(name, std::string("PCL cannot read the file: ") + e.what());
  }
  if (rc < 0) throw DataError(name, std::string("PCL cannot read the ") + (f == MapFormat::pcd ? "PCD" : "PLY") + " file");
  for (const auto& fl : cloud.fields) info.fields.push_back(fl.name);
  const auto fx = field(cloud, "x"), fy = field(cloud, "y"), fz = field(cloud, "z");
  if (!fx || !fy || !fz) throw DataError(name, "the cloud has no float x, y and z fields");
  const std::uint64_t n = std::uint64_t(cloud.width) * cloud.height;
  if (n * cloud.point_step > cloud.data.size()) throw DataError(name, "the cloud's data is shorter than its header says");
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::uint8_t* p = cloud.data.data() + i * cloud.point_step;
    const Vec3 v(readField(p, *fx), readField(p, *fy), readField(p, *fz));
    if (!v.allFinite() || v.cwiseAbs().maxCoeff() > 1e7) {
      ++info.nan_points;
      continue;
    }
    pts.push_back(v.cast<float>());
    info.bounds.extend(v);
  }
  info.points = pts.size();
  return pts;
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
