// readPcd: the x, y, z of every point of a PCD file (PCL's format, v0.7), in each of its three
// encodings: ascii (one point a line), binary (the points one after another) and binary_compressed
// (one LZF block holding the fields one after another). Our own reader rather than PCL's: PCL's
// trusts its header (it allocated terabytes for a 100-byte file) and crashed on inputs the fuzzer
// found; here every declared size is checked against the bytes present before anything is allocated.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

#include "core/error.hpp"
#include "map/detail.hpp"

namespace mmm::map::detail {
namespace {

struct PcdField {
  std::string name;
  char type = 'F';  // F, I or U
  std::uint64_t size = 4, count = 1;
};

struct PcdLayout {
  std::vector<PcdField> fields;
  std::uint64_t points = 0, point_step = 0;
  std::string data;         // ascii, binary or binary_compressed
  std::size_t data_at = 0;  // first byte after the DATA line
};

// Reads and checks the header: every line known, every key once, FIELDS, SIZE, TYPE and COUNT of one
// length, WIDTH x HEIGHT = POINTS, and the data the header declares present in the bytes that follow.
PcdLayout readPcdHeader(ByteSpan b, const std::string& name) {
  const std::string text(reinterpret_cast<const char*>(b.data()), std::min<std::size_t>(b.size(), 1 << 16));
  PcdLayout out;
  std::size_t p = 0;
  std::vector<std::string> names;
  std::vector<std::uint64_t> sizes, counts;
  std::vector<char> types;
  std::uint64_t width = 0, height = 1, points = 0;
  std::set<std::string> seen;
  auto numbers = [&](std::istringstream& in, std::vector<std::uint64_t>& v, std::size_t at) {
    std::string tok;
    while (in >> tok) {
      std::uint64_t x = 0;
      auto r = std::from_chars(tok.data(), tok.data() + tok.size(), x);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size() || x > (1u << 20))
        throw DataError(name, at, "PCD header: '" + tok.substr(0, 32) + "' is not a valid count");
      v.push_back(x);
    }
  };
  while (out.data.empty()) {
    const std::size_t end = text.find('\n', p);
    if (end == std::string::npos) throw DataError(name, p, "truncated: PCD header has no DATA line");
    std::string content = text.substr(p, end - p);
    const std::size_t at = p;
    p = end + 1;
    if (!content.empty() && content.back() == '\r') content.pop_back();
    std::istringstream line(content);
    std::string key;
    if (!(line >> key) || key[0] == '#') continue;
    if (std::any_of(content.begin(), content.end(), [](char c) { return (unsigned char)c < 0x20 && c != '\t'; }))
      throw DataError(name, at, "PCD header: control character in the " + key.substr(0, 32) + " line");
    if (!seen.insert(key).second) throw DataError(name, at, "PCD header: " + key.substr(0, 32) + " given twice");
    if (key == "FIELDS") {
      std::string f;
      while (line >> f) names.push_back(f);
    } else if (key == "SIZE") {
      numbers(line, sizes, at);
    } else if (key == "COUNT") {
      numbers(line, counts, at);
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::string tok, extra;
      line >> tok;
      std::uint64_t x = 0;
      auto r = std::from_chars(tok.data(), tok.data() + tok.size(), x);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size() || line >> extra)
        throw DataError(name, at, "PCD header: bad " + key);
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = x;
    } else if (key == "TYPE") {
      std::string t;
      while (line >> t) {
        if (t != "F" && t != "I" && t != "U") throw DataError(name, at, "PCD header: TYPE '" + t.substr(0, 32) + "' is not F, I or U");
        types.push_back(t[0]);
      }
    } else if (key == "DATA") {
      std::string extra;
      if (!(line >> out.data) || line >> extra) throw DataError(name, at, "PCD header: DATA takes one word");
      out.data_at = p;
      if (out.data != "ascii" && out.data != "binary" && out.data != "binary_compressed")
        throw DataError(name, at, "PCD DATA '" + out.data.substr(0, 32) + "' is not ascii, binary or binary_compressed");
    } else if (key != "VERSION" && key != "VIEWPOINT") {
      throw DataError(name, at, "PCD header: unknown line '" + key.substr(0, 32) + "'");
    }
  }
  if (!seen.count("WIDTH") || !seen.count("POINTS")) throw DataError(name, "PCD header lacks WIDTH or POINTS");
  if (names.empty() || sizes.size() != names.size()) throw DataError(name, "PCD header: FIELDS and SIZE do not match");
  if (counts.empty()) counts.assign(names.size(), 1);
  if (counts.size() != names.size()) throw DataError(name, "PCD header: FIELDS and COUNT do not match");
  if (types.empty()) types.assign(names.size(), 'F');  // (what PCL assumes)
  if (types.size() != names.size()) throw DataError(name, "PCD header: FIELDS and TYPE do not match");
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (types[i] == 'F' ? sizes[i] != 4 && sizes[i] != 8 : sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8)
      throw DataError(name, "PCD header: field '" + names[i].substr(0, 32) + "' of TYPE " + types[i] + " cannot have SIZE " +
                                std::to_string(sizes[i]));
    if (counts[i] == 0) throw DataError(name, "PCD header: field '" + names[i].substr(0, 32) + "' has COUNT 0");
    out.fields.push_back({names[i], types[i], sizes[i], counts[i]});
    out.point_step += sizes[i] * counts[i];
  }
  if (width > (1u << 28) || height > (1u << 28) || points > (std::uint64_t(1) << 28) || points != width * height)
    throw DataError(name, "PCD header declares " + std::to_string(width) + " x " + std::to_string(height) + " points (POINTS " +
                              std::to_string(points) + "): inconsistent or more than the limit of 2^28");
  if (out.point_step > 4096) throw DataError(name, "PCD header: points of more than 4096 bytes");
  out.points = points;
  const std::uint64_t left = b.size() - std::min<std::uint64_t>(b.size(), out.data_at);
  const std::uint64_t want = points * out.point_step;
  if (out.data == "binary" && want > left)
    throw DataError(name, out.data_at, "truncated: PCD header declares " + std::to_string(points) + " points (" +
                                           std::to_string(want) + " bytes), " + std::to_string(left) + " present");
  if (out.data == "ascii" && points * names.size() * 2 > left + 1)
    throw DataError(name, out.data_at, "truncated: PCD header declares " + std::to_string(points) + " points, the text is too short");
  return out;
}

// liblzf's format (what PCL writes): a control byte below 32 starts a run of ctrl + 1 literal bytes;
// any other is a back reference of length (ctrl >> 5) + 2 (7: plus the next byte) at distance
// ((ctrl & 31) << 8) + next byte + 1. Every read and write is checked; the output must fill `out`.
void lzfDecompress(ByteSpan in, std::vector<std::uint8_t>& out, const std::string& name, std::size_t at) {
  std::size_t i = 0, o = 0;
  auto bad = [&](const char* what) { return DataError(name, at + i, std::string("compressed PCD block: ") + what); };
  while (i < in.size()) {
    const unsigned ctrl = in[i++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (len > in.size() - i) throw bad("literal run past the end of the block");
      if (len > out.size() - o) throw bad("unpacks to more bytes than the header says");
      std::memcpy(out.data() + o, in.data() + i, len);
      i += len;
      o += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (i >= in.size()) throw bad("back reference past the end of the block");
        len += in[i++];
      }
      if (i >= in.size()) throw bad("back reference past the end of the block");
      const std::size_t distance = ((ctrl & 31u) << 8) + in[i++] + 1;
      len += 2;
      if (distance > o) throw bad("back reference before the start of the data");
      if (len > out.size() - o) throw bad("unpacks to more bytes than the header says");
      for (std::size_t k = 0; k < len; ++k, ++o) out[o] = out[o - distance];  // (may overlap itself)
    }
  }
  if (o != out.size())
    throw DataError(name, at, "compressed PCD block unpacks to " + std::to_string(o) + " bytes, the header needs " +
                                  std::to_string(out.size()));
}

// The first value of a float field, or none when the field is missing or not a float.
std::optional<std::size_t> floatField(const PcdLayout& l, const char* n) {
  for (std::size_t i = 0; i < l.fields.size(); ++i)
    if (l.fields[i].name == n) return l.fields[i].type == 'F' ? std::optional<std::size_t>(i) : std::nullopt;
  return std::nullopt;
}

double floatAt(const std::uint8_t* p, std::uint64_t size) {
  if (size == 4) {
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  double v;
  std::memcpy(&v, p, 8);
  return v;
}

}  // namespace

std::vector<Eigen::Vector3f> readPcd(ByteSpan b, const std::string& name, MapInfo& info) {
  const PcdLayout l = readPcdHeader(b, name);
  info.encoding = l.data;
  for (const auto& f : l.fields) info.fields.push_back(f.name);
  const auto fx = floatField(l, "x"), fy = floatField(l, "y"), fz = floatField(l, "z");
  if (!fx || !fy || !fz) throw DataError(name, "the cloud has no float x, y and z fields");
  const std::size_t xyz[3] = {*fx, *fy, *fz};
  // Where each field starts within a point (binary), within the data (binary_compressed: the fields
  // one after another), and which value of a line it is (ascii).
  std::vector<std::uint64_t> in_point(l.fields.size()), in_block(l.fields.size()), in_line(l.fields.size());
  for (std::size_t i = 1; i < l.fields.size(); ++i) {
    const auto& f = l.fields[i - 1];
    in_point[i] = in_point[i - 1] + f.size * f.count;
    in_block[i] = in_block[i - 1] + f.size * f.count * l.points;
    in_line[i] = in_line[i - 1] + f.count;
  }
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(l.points);
  const ByteSpan data = b.subspan(std::min(b.size(), l.data_at));
  if (l.data == "binary") {
    for (std::uint64_t k = 0; k < l.points; ++k) {
      const std::uint8_t* p = data.data() + k * l.point_step;
      Vec3 v;
      for (int a = 0; a < 3; ++a) v[a] = floatAt(p + in_point[xyz[a]], l.fields[xyz[a]].size);
      keepPoint(v, pts, info);
    }
  } else if (l.data == "binary_compressed") {
    if (data.size() < 8) throw DataError(name, l.data_at, "truncated: compressed PCD block header missing");
    std::uint32_t packed, unpacked;
    std::memcpy(&packed, data.data(), 4);
    std::memcpy(&unpacked, data.data() + 4, 4);
    if (packed > data.size() - 8)
      throw DataError(name, l.data_at, "truncated: compressed PCD block of " + std::to_string(packed) + " bytes, " +
                                           std::to_string(data.size() - 8) + " present");
    if (unpacked != l.points * l.point_step)
      throw DataError(name, l.data_at + 4, "compressed PCD block unpacks to " + std::to_string(unpacked) +
                                               " bytes, the header needs " + std::to_string(l.points * l.point_step));
    // LZF expands at most 88 times (3 bytes for a 264-byte back reference): more is a lie of the header.
    if (unpacked > 90 * std::uint64_t(packed) + 64)
      throw DataError(name, l.data_at, "compressed PCD block of " + std::to_string(packed) + " bytes cannot unpack to " +
                                           std::to_string(unpacked));
    std::vector<std::uint8_t> block(unpacked);
    lzfDecompress(data.subspan(8, packed), block, name, l.data_at + 8);
    for (std::uint64_t k = 0; k < l.points; ++k) {
      Vec3 v;
      for (int a = 0; a < 3; ++a) {
        const auto& f = l.fields[xyz[a]];
        v[a] = floatAt(block.data() + in_block[xyz[a]] + k * f.size * f.count, f.size);
      }
      keepPoint(v, pts, info);
    }
  } else {
    // ascii: whitespace-separated values, the point's values in field order (one point a line in
    // files PCL writes; line breaks are not required here). nan and inf read as such.
    std::size_t at = std::min(b.size(), l.data_at);  // (offsets into the whole file, for messages)
    std::uint64_t values = 0;
    for (const auto& f : l.fields) values += f.count;
    std::vector<std::string_view> tok(values);
    for (std::uint64_t k = 0; k < l.points; ++k) {
      for (auto& t : tok) {
        t = nextCloudToken(b, at);
        if (t.empty())
          throw DataError(name, at, "truncated: PCD text ends at point " + std::to_string(k) + " of " + std::to_string(l.points));
      }
      Vec3 v;
      for (int a = 0; a < 3; ++a) {
        const std::string_view t = tok[in_line[xyz[a]]];
        if (!parseCloudNumber(t, int(l.fields[xyz[a]].size), v[a]))
          throw DataError(name, std::size_t(t.data() - reinterpret_cast<const char*>(b.data())),
                          "PCD point " + std::to_string(k) + ": '" + std::string(t.substr(0, 32)) + "' is not a number");
      }
      keepPoint(v, pts, info);
    }
  }
  info.points = pts.size();
  return pts;
}

}  // namespace mmm::map::detail
