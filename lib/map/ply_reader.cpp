// readPly: the x, y, z of every vertex of a PLY file, ascii or binary of either byte order; other
// elements (faces, edges, anything) are walked over. Our own reader rather than PCL's: PCL's allocated
// whatever the header declared (48 GB for a 400-byte file) and asserts on headers the fuzzer found;
// here every count is checked against the bytes present before anything is allocated.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>

#include "core/error.hpp"
#include "map/detail.hpp"

namespace mmm::map::detail {
namespace {

enum class PlyFormat { ascii, little, big };

struct PlyProperty {
  std::string name;
  int size = 0;            // bytes of the scalar (the items' for a list)
  char kind = 'f';         // f: float, i: signed, u: unsigned (of the items, for a list)
  int count_size = 0;      // a list: bytes of its count (unsigned or signed integer); 0: a scalar
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyLayout {
  PlyFormat format = PlyFormat::ascii;
  std::string format_name;
  std::vector<PlyElement> elements;
  std::size_t data_at = 0;
};

bool plyType(const std::string& t, int& size, char& kind) {
  static const struct {
    const char* name;
    int size;
    char kind;
  } types[] = {{"char", 1, 'i'},  {"int8", 1, 'i'},   {"uchar", 1, 'u'},  {"uint8", 1, 'u'},   {"short", 2, 'i'},
               {"int16", 2, 'i'}, {"ushort", 2, 'u'}, {"uint16", 2, 'u'}, {"int", 4, 'i'},     {"int32", 4, 'i'},
               {"uint", 4, 'u'},  {"uint32", 4, 'u'}, {"float", 4, 'f'},  {"float32", 4, 'f'}, {"double", 8, 'f'},
               {"float64", 8, 'f'}};
  for (const auto& x : types)
    if (t == x.name) {
      size = x.size;
      kind = x.kind;
      return true;
    }
  return false;
}

// Reads the header; checks each count (at most 2^28) and that the records it declares could fit in
// the bytes after end_header (binary: the scalars' and lists' counts' sizes; ascii: two characters a value).
PlyLayout readPlyHeader(ByteSpan b, const std::string& name) {
  const std::string text(reinterpret_cast<const char*>(b.data()), std::min<std::size_t>(b.size(), 1 << 16));
  if (text.compare(0, 3, "ply") != 0) throw DataError(name, 0, "not a PLY file (no 'ply' line)");
  PlyLayout out;
  std::size_t p = 0;
  for (bool end = false; !end;) {
    const std::size_t eol = text.find('\n', p);
    if (eol == std::string::npos) throw DataError(name, p, "truncated: PLY header has no end_header line");
    std::istringstream line(text.substr(p, eol - p));
    const std::size_t at = p;
    p = eol + 1;
    std::string key;
    if (!(line >> key)) continue;
    if (key == "format") {
      if (!out.format_name.empty()) throw DataError(name, at, "PLY header: format given twice");
      line >> out.format_name;
      if (out.format_name == "ascii") out.format = PlyFormat::ascii;
      else if (out.format_name == "binary_little_endian") out.format = PlyFormat::little;
      else if (out.format_name == "binary_big_endian") out.format = PlyFormat::big;
      else throw DataError(name, at, "PLY format '" + out.format_name.substr(0, 32) + "' is not ascii or binary");
    } else if (key == "element") {
      std::string count;
      PlyElement e;
      line >> e.name >> count;
      auto r = std::from_chars(count.data(), count.data() + count.size(), e.count);
      if (r.ec != std::errc() || r.ptr != count.data() + count.size() || count.empty() || e.count > (std::uint64_t(1) << 28))
        throw DataError(name, at, "PLY element '" + e.name.substr(0, 32) + "': count '" + count.substr(0, 32) +
                                      "' is not a count or more than the limit of 2^28");
      out.elements.push_back(e);
    } else if (key == "property") {
      if (out.elements.empty()) throw DataError(name, at, "PLY property before any element");
      PlyProperty prop;
      std::string type;
      line >> type;
      if (type == "list") {
        std::string count_type, item_type;
        char count_kind = 0;
        line >> count_type >> item_type >> prop.name;
        if (!plyType(count_type, prop.count_size, count_kind) || count_kind == 'f' || !plyType(item_type, prop.size, prop.kind))
          throw DataError(name, at, "PLY list property of unknown types '" + count_type.substr(0, 16) + "', '" +
                                        item_type.substr(0, 16) + "'");
      } else {
        line >> prop.name;
        if (!plyType(type, prop.size, prop.kind)) throw DataError(name, at, "PLY property of unknown type '" + type.substr(0, 32) + "'");
      }
      if (out.elements.back().properties.size() >= 1024) throw DataError(name, at, "PLY element of more than 1024 properties");
      out.elements.back().properties.push_back(prop);
    } else if (key == "end_header") {
      end = true;
    } else if (key != "ply" && key != "comment" && key != "obj_info") {
      throw DataError(name, at, "PLY header: unknown line '" + key.substr(0, 32) + "'");
    }
  }
  if (out.format_name.empty()) throw DataError(name, "PLY header has no format line");
  out.data_at = p;
  const std::uint64_t left = b.size() - std::min<std::uint64_t>(b.size(), p);
  std::uint64_t need = 0;
  for (const auto& e : out.elements) {
    std::uint64_t per = 0;
    for (const auto& prop : e.properties) per += out.format == PlyFormat::ascii ? 2 : prop.count_size ? prop.count_size : prop.size;
    need += e.count * per;
  }
  if (need > left + 1)
    throw DataError(name, p, "truncated: the PLY header declares records of at least " + std::to_string(need) + " bytes, " +
                                 std::to_string(left) + " present");
  return out;
}

// One value of a record, as a double, from the bytes or the text; moves the cursor past it.
class PlyCursor {
 public:
  PlyCursor(ByteSpan all, std::size_t at, PlyFormat f, const std::string& name) : all_(all), at_(at), format_(f), name_(name) {}

  double value(int size, char kind) {
    if (format_ == PlyFormat::ascii) return text(size);
    if (size > 0 && std::size_t(size) > all_.size() - std::min(all_.size(), at_))
      throw DataError(name_, at_, "truncated: the PLY data ends inside a record");
    std::uint8_t raw[8];
    std::memcpy(raw, all_.data() + at_, size);
    at_ += size;
    if ((format_ == PlyFormat::big) != (std::endian::native == std::endian::big)) std::reverse(raw, raw + size);
    switch (kind == 'f' ? size : kind == 'i' ? -size : 10 + size) {
      case 4: return read<float>(raw);
      case 8: return read<double>(raw);
      case -1: return read<std::int8_t>(raw);
      case -2: return read<std::int16_t>(raw);
      case -4: return read<std::int32_t>(raw);
      case 11: return read<std::uint8_t>(raw);
      case 12: return read<std::uint16_t>(raw);
      default: return read<std::uint32_t>(raw);
    }
  }
  std::size_t at() const { return at_; }

 private:
  template <class T>
  static double read(const std::uint8_t* raw) {
    T v;
    std::memcpy(&v, raw, sizeof v);
    return double(v);
  }
  double text(int size) {
    const std::string_view t = nextCloudToken(all_, at_);
    const std::size_t start = at_ - t.size();
    if (t.empty()) throw DataError(name_, start, "truncated: the PLY text ends inside a record");
    double v = 0;
    if (!parseCloudNumber(t, size, v)) throw DataError(name_, start, "PLY value '" + std::string(t.substr(0, 32)) + "' is not a number");
    return v;
  }

  ByteSpan all_;
  std::size_t at_;
  PlyFormat format_;
  const std::string& name_;
};

}  // namespace

std::vector<Eigen::Vector3f> readPly(ByteSpan b, const std::string& name, MapInfo& info) {
  const PlyLayout l = readPlyHeader(b, name);
  info.encoding = l.format_name;
  PlyCursor cursor(b, l.data_at, l.format, name);
  std::vector<Eigen::Vector3f> pts;
  bool found = false;
  for (const auto& e : l.elements) {
    const bool vertex = e.name == "vertex";
    found |= vertex;
    int xyz[3] = {-1, -1, -1};
    if (vertex) {
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const auto& prop = e.properties[i];
        info.fields.push_back(prop.name);
        for (int a = 0; a < 3; ++a)
          if (prop.name == std::string(1, char('x' + a)) && !prop.count_size && prop.kind == 'f') xyz[a] = int(i);
      }
      if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) throw DataError(name, "the cloud has no float x, y and z fields");
      pts.reserve(e.count);
    }
    Vec3 v = Vec3::Zero();
    for (std::uint64_t k = 0; k < e.count; ++k) {
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const auto& prop = e.properties[i];
        if (prop.count_size) {
          const std::size_t at = cursor.at();
          const double items = cursor.value(prop.count_size, 'u');
          if (!(items >= 0 && items <= 1 << 20) || items != std::floor(items))
            throw DataError(name, at, "PLY list of " + std::to_string(items) + " items");
          for (int j = 0; j < int(items); ++j) cursor.value(prop.size, prop.kind);
        } else {
          const double x = cursor.value(prop.size, prop.kind);
          for (int a = 0; a < 3; ++a)
            if (int(i) == xyz[a]) v[a] = x;
        }
      }
      if (vertex) keepPoint(v, pts, info);
    }
    if (vertex) break;  // (what follows the vertices is not needed)
  }
  if (!found) throw DataError(name, "the PLY file has no vertex element");
  info.points = pts.size();
  return pts;
}

}  // namespace mmm::map::detail
