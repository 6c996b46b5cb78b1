#include "formats/packet.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.hpp"

namespace mmm::formats {
namespace {

constexpr std::size_t kPolytopeHead = 88;  // POLY bytes before the refinement-ray table
// Deflate expands nothing by more than this factor in reverse: a declared inflated size above
// 1032 x the compressed bytes (zlib's limit) plus a little is a lie, refused before allocating.
constexpr std::uint64_t kMaxInflateRatio = 1032;

std::uint16_t u16At(ByteSpan b, std::size_t at) {
  std::uint16_t v;
  std::memcpy(&v, b.data() + at, 2);
  return v;
}
std::uint32_t u32At(ByteSpan b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// The prediction of each ray's range from what the decoder already has: the pattern, the obstacle
// bits, and the ranges decoded before it. A free ray (bit 0) mostly ran its full length: predicted
// floor(L / quantum). An obstacle ray, from the obstacle rays next to it: within a ring, LOCO-I's
// median edge detector over the neighbours at the previous azimuth, just below and diagonal (it
// follows surfaces along either axis), or the one of them there is; a refinement ray whose two
// parents hit, the point where the line through their end points crosses it (a plane's answer);
// with one obstacle parent, its range; with nothing to go by, half the full length.
class RangePredictor {
 public:
  explicit RangePredictor(const PolytopeRecord& rec)
      : rec_(rec), base_(rec.pattern.baseRays()), rv_(rec.pattern.rays_v), rh_(rec.pattern.rays_h) {
    const auto offsets = sampleOffsets(rec);
    full_.reserve(offsets.size());
    norm_.reserve(offsets.size());
    for (const auto& s : offsets) {
      norm_.push_back(s.norm());
      full_.push_back(std::floor(maxRayLength(rec, s / norm_.back()) / double(rec.quantum)));
    }
  }
  std::int64_t free(std::uint32_t i) const { return std::int64_t(std::min(full_[i], 65535.0)); }
  // Ray i is an obstacle ray; `r` holds every earlier obstacle ray's range.
  std::int64_t obstacle(const std::vector<std::uint16_t>& r, std::uint32_t i) const {
    const auto& hit = rec_.obstacle;
    if (i >= base_) {
      const auto& e = rec_.extra[i - base_];
      const bool a = hit[e[0]], b = hit[e[1]];
      if (a && b) {
        const double xa = r[e[0]] / norm_[e[0]], xb = r[e[1]] / norm_[e[1]];
        return xa + xb > 0 ? std::int64_t(std::floor(norm_[i] * 2 * xa * xb / (xa + xb) + 0.5)) : 0;
      }
      if (a || b) return r[a ? e[0] : e[1]];
      return free(i) / 2;
    }
    const std::uint32_t k = i % rv_, j = (i / rv_) % rh_;
    const bool has_left = j > 0 && hit[i - rv_], has_below = k > 0 && hit[i - 1];
    if (has_left && has_below && hit[i - rv_ - 1]) {
      const std::int64_t left = r[i - rv_], below = r[i - 1], diag = r[i - rv_ - 1];
      if (diag >= std::max(left, below)) return std::min(left, below);
      if (diag <= std::min(left, below)) return std::max(left, below);
      return left + below - diag;
    }
    if (has_left) return r[i - rv_];
    if (has_below) return r[i - 1];
    return free(i) / 2;
  }

 private:
  const PolytopeRecord& rec_;
  std::uint32_t base_, rv_, rh_;
  std::vector<double> full_, norm_;
};

void putVarint(Bytes& out, std::uint32_t v) {
  while (v >= 0x80) {
    out.push_back(std::uint8_t(v | 0x80));
    v >>= 7;
  }
  out.push_back(std::uint8_t(v));
}

// LEB128, at most 5 bytes for 32 bits.
std::uint32_t varint(ByteReader& in) {
  const auto at = in.offset();
  std::uint32_t v = 0;
  for (int shift = 0;; shift += 7) {
    const auto byte = in.get<std::uint8_t>("variable-length integer");
    if (shift == 28 && byte > 0x0f) in.fail(at, "variable-length integer is too long");
    v |= std::uint32_t(byte & 0x7f) << shift;
    if (!(byte & 0x80)) return v;
  }
}

std::uint32_t zigzag(std::int64_t d) { return std::uint32_t(d >= 0 ? 2 * d : -2 * d - 1); }
std::int64_t unzigzag(std::uint32_t v) { return (v & 1) ? -std::int64_t(v >> 1) - 1 : std::int64_t(v >> 1); }

// Refinement rays come from bisection walks (castPolytope bisects a pair, then the new ray with
// one end, and so on): a ray's parents are mostly the two rays just made or the previous ray's
// parents. Each ray gets one symbol 5 x code(a) + code(b), code 0: the ray just before it, 1: the
// one before that, 2: the previous ray's first parent, 3: its second parent, 4: given explicitly
// (a: zigzag of a minus the last explicit a; b: zigzag of b - a; LEB128), in a second stream.
struct ParentCodes {
  Bytes symbols, explicit_ids;
};
ParentCodes encodeParents(const PolytopeRecord& p) {
  ParentCodes out;
  out.symbols.reserve(p.extra.size());
  std::int64_t pa = -1, pb = -1, last_explicit = 0;
  const std::int64_t base = p.pattern.baseRays();
  for (std::size_t e = 0; e < p.extra.size(); ++e) {
    const std::int64_t n = base + std::int64_t(e), a = p.extra[e][0], b = p.extra[e][1];
    auto code = [&](std::int64_t x) { return x == n - 1 ? 0 : x == n - 2 ? 1 : x == pa ? 2 : x == pb ? 3 : 4; };
    const int ca = code(a), cb = code(b);
    out.symbols.push_back(std::uint8_t(5 * ca + cb));
    if (ca == 4) {
      putVarint(out.explicit_ids, zigzag(a - last_explicit));
      last_explicit = a;
    }
    if (cb == 4) putVarint(out.explicit_ids, zigzag(b - a));
    pa = a;
    pb = b;
  }
  return out;
}

Bytes deflateRaw(const Bytes& in) {
  z_stream z{};
  if (deflateInit2(&z, 9, Z_DEFLATED, -15, 9, Z_DEFAULT_STRATEGY) != Z_OK) throw Error(ExitCode::software, "zlib: deflateInit2 failed");
  Bytes out(deflateBound(&z, uLong(in.size())));
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = uInt(in.size());
  z.next_out = out.data();
  z.avail_out = uInt(out.size());
  const int rc = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw Error(ExitCode::software, "zlib: deflate did not finish");
  return out;
}

// Inflates exactly `size` bytes, growing the output as bytes arrive (never by the declared size alone).
Bytes inflateRaw(ByteSpan in, std::uint64_t size, const std::string& file, std::uint64_t offset) {
  z_stream z{};
  if (inflateInit2(&z, -15) != Z_OK) throw Error(ExitCode::software, "zlib: inflateInit2 failed");
  Bytes out;
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = uInt(in.size());
  int rc = Z_OK;
  while (rc == Z_OK) {
    const std::size_t have = out.size();
    const std::size_t grow = std::min<std::uint64_t>(std::max<std::size_t>(have, 1 << 16), size + 1 - have);
    out.resize(have + grow);
    z.next_out = out.data() + have;
    z.avail_out = uInt(grow);
    rc = inflate(&z, Z_NO_FLUSH);
    out.resize(z.total_out);
    if (rc == Z_OK && z.avail_out != 0 && z.avail_in == 0) rc = Z_BUF_ERROR;  // input ended inside the stream
    if (out.size() > size) rc = Z_DATA_ERROR;
  }
  const auto used = z.total_in;
  inflateEnd(&z);
  if (rc != Z_STREAM_END) throw DataError(file, offset, "packed polytopes: the deflate stream is corrupt or cut short");
  if (out.size() != size)
    throw DataError(file, offset, "packed polytopes: inflated to " + std::to_string(out.size()) + " bytes, " +
                                      std::to_string(size) + " declared");
  if (used != in.size()) throw DataError(file, offset + used, "packed polytopes: bytes after the end of the deflate stream");
  return out;
}

void checkIntegrity(const PacketFile& p, const std::string& file, std::uint64_t at) {
  for (std::size_t i = 0; i < p.polytopes.size(); ++i) {
    const auto& q = p.polytopes[i];
    if (i > 0 && std::tie(p.polytopes[i - 1].robot, p.polytopes[i - 1].sequence) >= std::tie(q.robot, q.sequence))
      throw DataError(file, at, "packed polytope " + std::to_string(i) + " is out of (robot, sequence) order or repeated");
    if (q.sequence >= nextSequence(p.head, q.robot) || q.sequence < nextSequence(p.base, q.robot))
      throw DataError(file, at, "packed polytope (robot " + std::to_string(q.robot) + ", sequence " + std::to_string(q.sequence) +
                                    ") is outside what the packet's version vectors say it carries");
  }
}

}  // namespace

std::uint32_t nextSequence(const VersionVector& v, std::uint32_t robot) {
  const auto it = std::lower_bound(v.begin(), v.end(), robot, [](const VersionEntry& e, std::uint32_t r) { return e.robot < r; });
  return it != v.end() && it->robot == robot ? it->next_sequence : 0;
}

VersionVector maxVersions(const VersionVector& a, const VersionVector& b) {
  VersionVector out;
  out.reserve(a.size() + b.size());
  std::size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && a[i].robot < b[j].robot)) out.push_back(a[i++]);
    else if (i == a.size() || b[j].robot < a[i].robot) out.push_back(b[j++]);
    else out.push_back({a[i].robot, std::max(a[i++].next_sequence, b[j++].next_sequence)});
  }
  return out;
}

bool dominates(const VersionVector& a, const VersionVector& b) {
  return std::all_of(b.begin(), b.end(), [&](const VersionEntry& e) { return nextSequence(a, e.robot) >= e.next_sequence; });
}

// Per polytope, the inflated stream holds: the 88 fixed bytes of its POLY payload, its refinement
// rays' parents (a symbol a ray, then the explicit indices; see ParentCodes), its obstacle bits, then the range residuals (range minus prediction,
// zigzag, LEB128) of its free rays and then of its obstacle rays, each in ray order. Grouping the
// free rays' residuals (nearly all zero) apart from the obstacle rays' helps deflate.
Bytes packPolytopes(const std::vector<PolytopeRecord>& polytopes) {
  Bytes raw;
  for (const auto& p : polytopes) {
    const Bytes poly = encodePolytope(p);
    const std::size_t head = kPolytopeHead + 8 * p.extra.size(), n = p.range.size();
    raw.insert(raw.end(), poly.begin(), poly.begin() + std::ptrdiff_t(kPolytopeHead));
    const ParentCodes codes = encodeParents(p);
    raw.insert(raw.end(), codes.symbols.begin(), codes.symbols.end());
    raw.insert(raw.end(), codes.explicit_ids.begin(), codes.explicit_ids.end());
    raw.insert(raw.end(), poly.begin() + std::ptrdiff_t(head + 2 * n), poly.end());
    const RangePredictor predict(p);
    for (std::uint32_t i = 0; i < n; ++i)
      if (!p.obstacle[i]) putVarint(raw, zigzag(std::int64_t(p.range[i]) - predict.free(i)));
    for (std::uint32_t i = 0; i < n; ++i)
      if (p.obstacle[i]) putVarint(raw, zigzag(std::int64_t(p.range[i]) - predict.obstacle(p.range, i)));
  }
  const Bytes packed = deflateRaw(raw);
  // Sized first and filled by memcpy: GCC 12 sees a false -Wstringop-overflow in insert() here.
  Bytes out(8 + packed.size());
  const std::uint32_t counts[2] = {std::uint32_t(polytopes.size()), std::uint32_t(raw.size())};
  std::memcpy(out.data(), counts, 8);
  std::memcpy(out.data() + 8, packed.data(), packed.size());
  return out;
}

std::vector<PolytopeRecord> unpackPolytopes(ByteSpan payload, const std::string& file, std::uint64_t offset) {
  ByteReader r(payload, file, offset);
  const auto count_at = r.offset();
  const auto count = r.get<std::uint32_t>("packed polytope count");
  if (count > kMaxPacketPolytopes) r.fail(count_at, "packet declares " + std::to_string(count) + " polytopes, more than the limit");
  const auto size_at = r.offset();
  const auto size = r.get<std::uint32_t>("inflated size");
  const std::size_t compressed = r.remaining();
  if (size > kMaxChunkPayload || size > kMaxInflateRatio * compressed + 64)
    r.fail(size_at, "packed polytopes declare " + std::to_string(size) + " inflated bytes from " + std::to_string(compressed) +
                        " compressed ones: impossible for deflate");
  if (std::uint64_t(count) * kPolytopeHead > size)
    r.fail(count_at, std::to_string(count) + " polytopes cannot fit in " + std::to_string(size) + " bytes");
  const Bytes raw = inflateRaw(r.take(compressed, "deflate stream"), size, file, r.offset());

  const std::string where = file + " (inflated ZPOL)";
  ByteReader in(raw, where);
  std::vector<PolytopeRecord> out;
  out.reserve(count);
  for (std::uint32_t n = 0; n < count; ++n) {
    const std::string name = where + " polytope " + std::to_string(n);
    const std::size_t start = in.pos();
    const ByteSpan head = in.take(kPolytopeHead, "polytope header");
    const std::uint32_t rings = u16At(head, 64), rays_h = u16At(head, 66), rays_v = u16At(head, 68);
    const std::uint64_t base = std::uint64_t(rings) * rays_h * rays_v, extra = u32At(head, 84);
    if (rings == 0 || rings > kMaxRings || base > kMaxRays || extra > kMaxRays - base)
      in.fail(start + 64, "packed polytope " + std::to_string(n) + " has an impossible sampling pattern");
    const std::uint32_t rays = std::uint32_t(base + extra);
    in.need(extra + (rays + 7) / 8 + rays, 1, "refinement rays, obstacle bits and range residuals");
    // The fixed fields, refinement rays and obstacle bits first, checked with every range 0 (always
    // in bounds): the predictor needs the pattern.
    Bytes poly(head.begin(), head.end());
    poly.reserve(kPolytopeHead + 8 * extra + 2 * std::size_t(rays) + (rays + 7) / 8);
    ByteWriter w(poly);
    const ByteSpan symbols = in.take(extra, "refinement ray symbols");
    std::int64_t pa = -1, pb = -1, last_explicit = 0;
    for (std::uint32_t e = 0; e < extra; ++e) {
      const auto at = in.offset();
      const std::int64_t n = std::int64_t(base) + e;
      if (symbols[e] >= 25) in.fail(start + kPolytopeHead + e, "refinement ray symbol " + std::to_string(symbols[e]) + " is not below 25");
      auto parent = [&](int code, std::int64_t explicit_base, bool first) {
        switch (code) {
          case 0: return n - 1;
          case 1: return n - 2;
          case 2: return pa;
          case 3: return pb;
          default: {
            const std::int64_t x = explicit_base + unzigzag(varint(in));
            if (first) last_explicit = x;
            return x;
          }
        }
      };
      const std::int64_t a = parent(symbols[e] / 5, last_explicit, true);
      const std::int64_t b = parent(symbols[e] % 5, a, false);
      if (a < 0 || b < 0 || a >= n || b >= n) in.fail(at, "refinement ray's parent is not an earlier ray");
      w.put(std::uint32_t(a));
      w.put(std::uint32_t(b));
      pa = a;
      pb = b;
    }
    poly.resize(poly.size() + 2 * std::size_t(rays), 0);
    const ByteSpan bits = in.take((rays + 7) / 8, "obstacle bits");
    poly.insert(poly.end(), bits.begin(), bits.end());
    Chunk c;
    c.type = kPolytopeChunk;
    c.offset = c.payload_offset = start;
    c.payload = poly;
    PolytopeRecord rec = decodePolytope(c, name);
    const RangePredictor predict(rec);
    auto next = [&](std::int64_t prediction) {
      const auto at = in.offset();
      const std::int64_t x = prediction + unzigzag(varint(in));
      if (x < 0 || x > 0xffff) in.fail(at, "range residual gives a range outside 0..65535");
      return std::uint16_t(x);
    };
    for (std::uint32_t i = 0; i < rays; ++i)
      if (!rec.obstacle[i]) rec.range[i] = next(predict.free(i));
    for (std::uint32_t i = 0; i < rays; ++i)
      if (rec.obstacle[i]) rec.range[i] = next(predict.obstacle(rec.range, i));
    // The whole record checked again, ranges included, as a POLY chunk would be.
    const Bytes full = encodePolytope(rec);
    c.payload = full;
    out.push_back(decodePolytope(c, name));
  }
  if (in.remaining() != 0) in.fail(in.offset(), std::to_string(in.remaining()) + " bytes after the last packed polytope");
  return out;
}

Bytes writePacketFile(const PacketFile& p) {
  ContainerWriter w(Kind::packet);
  w.add(kLibraryHeaderChunk, encodeLibraryHeader(p.sender));
  Bytes header;
  header.reserve(8);
  ByteWriter hw(header);
  hw.put<std::uint32_t>(p.recipient);
  hw.put<std::uint32_t>(0);
  w.add(kPacketHeaderChunk, header);
  w.add(kVersionVectorChunk, encodeVersionVector(p.head));
  w.add(kBaseVersionChunk, encodeVersionVector(p.base));
  w.add(kPackedPolytopesChunk, packPolytopes(p.polytopes));
  return w.finish();
}

PacketFile readPacketFile(const Container& c, const std::string& file) {
  if (c.kind != Kind::packet)
    throw DataError(file, c.offset + 12, std::string("expected a packet, found a ") + kindName(c.kind));
  PacketFile out;
  bool lhdr = false, phdr = false, head = false, base = false, zpol = false;
  std::uint64_t zpol_at = 0;
  auto once = [&](bool& seen, const Chunk& ch) {
    if (seen) throw DataError(file, ch.offset, "second " + typeName(ch.type) + " chunk in a packet");
    seen = true;
  };
  for (const Chunk& ch : c.chunks) {
    if (ch.type == kLibraryHeaderChunk) {
      once(lhdr, ch);
      out.sender = decodeLibraryHeader(ch, file);
    } else if (ch.type == kPacketHeaderChunk) {
      once(phdr, ch);
      ByteReader r(ch.payload, file, ch.payload_offset);
      out.recipient = r.get<std::uint32_t>("recipient robot id");
      const auto at = r.offset();
      if (r.get<std::uint32_t>("reserved") != 0) r.fail(at, "reserved field is not zero");
      if (r.remaining() != 0) r.fail(r.offset(), "unexpected bytes after the packet header");
    } else if (ch.type == kVersionVectorChunk) {
      once(head, ch);
      out.head = decodeVersionVector(ch, file);
    } else if (ch.type == kBaseVersionChunk) {
      once(base, ch);
      out.base = decodeVersionVector(ch, file);
    } else if (ch.type == kPackedPolytopesChunk) {
      once(zpol, ch);
      if (!lhdr || !phdr || !head || !base) throw DataError(file, ch.offset, "ZPOL chunk before LHDR, PHDR, VVEC and VBAS");
      out.polytopes = unpackPolytopes(ch.payload, file, ch.payload_offset);
      zpol_at = ch.offset;
    } else {
      out.skipped.push_back(typeName(ch.type));
    }
  }
  if (!zpol) throw DataError(file, c.offset + c.size, "packet has no ZPOL chunk (or no LHDR, PHDR, VVEC, VBAS)");
  checkIntegrity(out, file, zpol_at);
  return out;
}

}  // namespace mmm::formats
