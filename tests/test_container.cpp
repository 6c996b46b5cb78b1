// The container and its records: round trips, version and kind checks, skipping unknown chunks,
// limits, and corruption (every truncation, 10,000 seeded bit flips and byte overwrites) ending in
// a clean DataError (exit 65), never a crash or a silently accepted file.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/crc32.hpp"
#include "core/error.hpp"
#include "formats/container.hpp"
#include "formats/records.hpp"
#include "info/describe.hpp"
#include "samples.hpp"

namespace mmm {
namespace {

namespace fmt = formats;

// Decodes everything a reader would: framing, CRCs, every record.
void decodeAll(ByteSpan b, const std::string& name) { info::describeFile(b, name, info::DescribeOptions{true}); }

// Rewrites the header CRC after a deliberate header edit, so that the check under test is reached.
void fixHeaderCrc(Bytes& b) {
  const std::uint32_t c = crc32(ByteSpan(b.data(), 16));
  std::memcpy(b.data() + 16, &c, 4);
}

// Rewrites a chunk's CRC after a deliberate payload edit.
void fixChunkCrc(Bytes& b, std::size_t chunk_at) {
  std::uint32_t len;
  std::memcpy(&len, b.data() + chunk_at, 4);
  const std::uint32_t c = crc32(ByteSpan(b.data() + chunk_at + 4, len + 4));
  std::memcpy(b.data() + chunk_at + 8 + len, &c, 4);
}

TEST(Container, PolytopeRoundTrip) {
  const auto p = test::samplePolytope(4, 9, Vec3(1, -2, 0.5));
  const Bytes b = fmt::writePolytopeFile(p);
  const auto c = fmt::parseContainer(b, "p.mmm");
  EXPECT_EQ(c.kind, fmt::Kind::polytope);
  EXPECT_EQ(c.size, b.size());
  const auto q = fmt::readPolytopeFile(c, "p.mmm").polytope;
  EXPECT_EQ(q.robot, 4u);
  EXPECT_EQ(q.sequence, 9u);
  EXPECT_EQ(q.origin, p.origin);
  EXPECT_EQ(q.range, p.range);
  EXPECT_EQ(q.obstacle, p.obstacle);
  EXPECT_EQ(q.extra, p.extra);
  EXPECT_EQ(fmt::encodePolytope(q), fmt::encodePolytope(p));  // bit for bit
}

TEST(Container, LibraryRoundTrip) {
  const auto lib = test::sampleLibrary();
  const Bytes b = fmt::writeLibraryFile(lib);
  const auto back = fmt::readLibraryFile(fmt::parseContainer(b, "l.mmm"), "l.mmm");
  EXPECT_EQ(back.header.owner, 1u);
  EXPECT_TRUE(back.header.bounded);
  EXPECT_EQ(back.header.region.max, lib.header.region.max);
  EXPECT_EQ(back.versions, lib.versions);
  ASSERT_EQ(back.polytopes.size(), 2u);
  EXPECT_EQ(fmt::writeLibraryFile(back), b);
}

// VGRD, the voxel grid a file's polytopes were cast in: kept through a polytope file and a library;
// one no reader can use (not finite, voxels below 1e-4 m or above 100 m, a margin outside [0, 10] m,
// the wrong length, a second one) is refused at its chunk, valid CRC or not.
TEST(Container, VoxelGridsRoundTripAndForgedOnesAreRefused) {
  const auto p = test::samplePolytope(4, 9, Vec3(1, -2, 0.5));
  const fmt::VoxelFaces g{Vec3(-3.25, 7, -0.5), 0.05, 0.1};
  const auto back = fmt::readPolytopeFile(fmt::parseContainer(fmt::writePolytopeFile(p, g), "p.mmm"), "p.mmm");
  ASSERT_TRUE(back.voxels);
  EXPECT_EQ(back.voxels->origin, g.origin);
  EXPECT_EQ(back.voxels->resolution, g.resolution);
  EXPECT_EQ(back.voxels->margin, g.margin);
  EXPECT_EQ(fmt::encodePolytope(back.polytope), fmt::encodePolytope(p));
  EXPECT_FALSE(fmt::readPolytopeFile(fmt::parseContainer(fmt::writePolytopeFile(p), "p.mmm"), "p.mmm").voxels);
  const auto lib = fmt::readLibraryFile(fmt::parseContainer(fmt::writeLibraryFile(test::sampleLibrary()), "l.mmm"), "l.mmm");
  ASSERT_TRUE(lib.voxels);
  EXPECT_EQ(lib.voxels->resolution, test::sampleVoxels().resolution);

  auto forged = [&](const Bytes& grid, int copies) {
    fmt::ContainerWriter w(fmt::Kind::polytope);
    for (int k = 0; k < copies; ++k) w.add(fmt::kVoxelGridChunk, grid);
    w.add(fmt::kPolytopeChunk, fmt::encodePolytope(p));
    return w.finish();
  };
  auto refused = [&](const Bytes& file, const std::string& what) {
    try {
      fmt::readPolytopeFile(fmt::parseContainer(file, "forged.mmm"), "forged.mmm");
      ADD_FAILURE() << "accepted: " << what;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("forged.mmm"), std::string::npos) << e.what();
      EXPECT_GE(e.offset(), fmt::kHeaderSize);
    }
  };
  auto gridBytes = [](Vec3 origin, double res, double margin) { return fmt::encodeVoxelFaces(fmt::VoxelFaces{origin, res, margin}); };
  refused(forged(gridBytes(Vec3(std::nan(""), 0, 0), 0.1, 0.2), 1), "origin");
  refused(forged(gridBytes(Vec3(0, 2e9, 0), 0.1, 0.2), 1), "origin");
  refused(forged(gridBytes(Vec3::Zero(), 0, 0.2), 1), "voxel size");
  refused(forged(gridBytes(Vec3::Zero(), 5e-5, 0.2), 1), "below 1e-4");
  refused(forged(gridBytes(Vec3::Zero(), 101, 0.2), 1), "voxel size");
  refused(forged(gridBytes(Vec3::Zero(), 0.1, -1), 1), "margin");
  refused(forged(gridBytes(Vec3::Zero(), 0.1, std::numeric_limits<double>::infinity()), 1), "margin");
  Bytes longer = gridBytes(Vec3::Zero(), 0.1, 0.2);
  longer.push_back(0);
  refused(forged(longer, 1), "unexpected bytes");
  refused(forged(Bytes(longer.begin(), longer.begin() + 39), 1), "truncated");
  refused(forged(gridBytes(Vec3::Zero(), 0.1, 0.2), 2), "second VGRD");
  // A writer given such a grid refuses it (a programming error, not data).
  EXPECT_THROW(fmt::writePolytopeFile(p, fmt::VoxelFaces{Vec3::Zero(), 0, 0}), Error);
}

TEST(Container, SampleOffsetsFollowThePattern) {
  const auto p = test::samplePolytope(1, 0, Vec3(0, 0, 1));
  const auto off = fmt::sampleOffsets(p);
  ASSERT_EQ(off.size(), p.rayCount());
  // Ring 0 has radius 4, ring 1 radius 2, in the horizontal plane.
  EXPECT_NEAR(off[0].head<2>().norm(), 4.0, 1e-6);
  EXPECT_NEAR(off[8 * 3].head<2>().norm(), 2.0, 1e-6);
  // Heights span the band clipped by the vertical field of view.
  EXPECT_NEAR(off[0].z(), -0.9, 1e-6);
  EXPECT_NEAR(off[2].z(), 1.0, 1e-6);                                    // the band's top, 2 m
  EXPECT_NEAR(off[8 * 3 + 2].z(), 2.0 * std::tan(15.0 * M_PI / 180.0), 1e-6);  // the view's top at 2 m
  // Refinement rays are the mid-points of their parents' offsets.
  EXPECT_TRUE(off[48].isApprox(0.5 * (off[0] + off[3])));
}

TEST(Container, UnknownMajorVersionIsRefused) {
  Bytes b = fmt::writePolytopeFile(test::samplePolytope(1, 0, Vec3(0, 0, 1)));
  b[8] = 2;
  fixHeaderCrc(b);
  try {
    fmt::parseContainer(b, "v2.mmm");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.offset(), 8u);
    EXPECT_NE(std::string(e.what()).find("not supported"), std::string::npos) << e.what();
  }
}

TEST(Container, NewerMinorVersionIsRead) {
  Bytes b = fmt::writePolytopeFile(test::samplePolytope(1, 0, Vec3(0, 0, 1)));
  b[10] = 9;
  fixHeaderCrc(b);
  EXPECT_EQ(fmt::parseContainer(b, "m.mmm").minor, 9);
}

TEST(Container, UnknownKindAndFlagsAreRefused) {
  Bytes b = fmt::writePolytopeFile(test::samplePolytope(1, 0, Vec3(0, 0, 1)));
  Bytes k = b;
  k[12] = 42;
  fixHeaderCrc(k);
  EXPECT_THROW(fmt::parseContainer(k, "k.mmm"), DataError);
  Bytes f = b;
  f[14] = 1;
  fixHeaderCrc(f);
  EXPECT_THROW(fmt::parseContainer(f, "f.mmm"), DataError);
}

TEST(Container, UnknownChunksAreSkipped) {
  for (const auto& [name, bytes] : test::goldenSamples()) {
    if (name != "library-unknown-chunk.mmm") continue;
    const auto lib = fmt::readLibraryFile(fmt::parseContainer(bytes, name), name);
    EXPECT_EQ(lib.skipped, std::vector<std::string>{"xNTE"});
    EXPECT_EQ(lib.polytopes.size(), 1u);
  }
}

TEST(Container, WrongKindForTheReaderIsRefused) {
  const Bytes b = fmt::writePolytopeFile(test::samplePolytope(1, 0, Vec3(0, 0, 1)));
  EXPECT_THROW(fmt::readLibraryFile(fmt::parseContainer(b, "p.mmm"), "p.mmm"), DataError);
}

TEST(Container, HugeDeclaredCountsAreRefusedAtOnce) {
  // A chunk that declares 4 GiB in a 100-byte file.
  fmt::ContainerWriter w(fmt::Kind::library);
  w.add(fmt::kLibraryHeaderChunk, fmt::encodeLibraryHeader({}));
  Bytes b = w.finish();
  const std::size_t chunk = fmt::kHeaderSize;
  std::uint32_t len = 0xFFFFFFF0u;
  Bytes big = b;
  std::memcpy(big.data() + chunk, &len, 4);
  EXPECT_THROW(fmt::parseContainer(big, "big.mmm"), DataError);
  // A version vector declaring a billion robots, with a valid CRC, in a small file.
  fmt::ContainerWriter v(fmt::Kind::library);
  v.add(fmt::kLibraryHeaderChunk, fmt::encodeLibraryHeader({}));
  Bytes vv;
  ByteWriter vw(vv);
  vw.put<std::uint32_t>(1000000000u);
  v.add(fmt::kVersionVectorChunk, vv);
  const Bytes vb = v.finish();
  EXPECT_LT(vb.size(), 128u);
  EXPECT_THROW(fmt::readLibraryFile(fmt::parseContainer(vb, "vv.mmm"), "vv.mmm"), DataError);
  // A polytope declaring 2^32-1 refinement rays.
  Bytes p = fmt::encodePolytope(test::samplePolytope(1, 0, Vec3(0, 0, 1)));
  std::uint32_t many = 0xFFFFFFFFu;
  std::memcpy(p.data() + 84, &many, 4);
  fmt::ContainerWriter pw(fmt::Kind::polytope);
  pw.add(fmt::kPolytopeChunk, p);
  const Bytes pb = pw.finish();
  EXPECT_THROW(fmt::readPolytopeFile(fmt::parseContainer(pb, "p.mmm"), "p.mmm"), DataError);
  // A pattern of 65535 x 65535 rays.
  Bytes q = fmt::encodePolytope(test::samplePolytope(1, 0, Vec3(0, 0, 1)));
  std::uint16_t wide = 65535;
  std::memcpy(q.data() + 66, &wide, 2);
  std::memcpy(q.data() + 68, &wide, 2);
  fmt::ContainerWriter qw(fmt::Kind::polytope);
  qw.add(fmt::kPolytopeChunk, q);
  const Bytes qb = qw.finish();
  EXPECT_THROW(fmt::readPolytopeFile(fmt::parseContainer(qb, "q.mmm"), "q.mmm"), DataError);
}

TEST(Container, NonFiniteFieldsAreRefusedEvenWithAGoodCrc) {
  Bytes b = fmt::writePolytopeFile(test::samplePolytope(1, 0, Vec3(0, 0, 1)));
  const double nan = std::nan("");
  std::memcpy(b.data() + fmt::kHeaderSize + 8 + 16, &nan, 8);  // origin x
  fixChunkCrc(b, fmt::kHeaderSize);
  try {
    decodeAll(b, "nan.mmm");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.offset(), fmt::kHeaderSize + 8 + 16);
  }
}

TEST(Container, RangesBeyondTheirRayAreRefused) {
  auto p = test::samplePolytope(1, 0, Vec3(0, 0, 1));
  p.range[5] = 60000;
  const Bytes b = fmt::writePolytopeFile(p);
  EXPECT_THROW(decodeAll(b, "r.mmm"), DataError);
}

TEST(Container, EveryTruncationOfEverySampleIsAnError) {
  for (const auto& [name, bytes] : test::goldenSamples()) {
    // A stream cut exactly between two containers is a shorter, valid stream.
    std::vector<std::size_t> boundaries;
    for (const auto& c : fmt::parseStream(bytes, name)) boundaries.push_back(c.offset + c.size);
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      const ByteSpan cut(bytes.data(), n);
      if (std::find(boundaries.begin(), boundaries.end(), n) != boundaries.end()) {
        EXPECT_NO_THROW(decodeAll(cut, name)) << name << " cut at a container boundary " << n;
        continue;
      }
      try {
        decodeAll(cut, name);
        ADD_FAILURE() << name << " truncated to " << n << " bytes was accepted";
      } catch (const DataError& e) {
        EXPECT_EQ(e.code(), ExitCode::data);
        EXPECT_LE(e.offset(), n) << name << " cut at " << n << ": " << e.what();
      }
    }
  }
}

TEST(Container, TenThousandSeededCorruptionsAreAllDetected) {
  const auto samples = test::goldenSamples();
  std::mt19937_64 rng(20261213);
  int detected = 0;
  for (int i = 0; i < 10000; ++i) {
    const auto& [name, original] = samples[rng() % samples.size()];
    Bytes b = original;
    const std::size_t at = rng() % b.size();
    switch (i % 3) {
      case 0: b[at] ^= std::uint8_t(1u << (rng() % 8)); break;              // one bit
      case 1: b[at] = std::uint8_t(b[at] + 1 + rng() % 255); break;         // one byte, changed
      default:                                                              // a run of up to 8 bytes
        for (std::size_t k = at; k < std::min(b.size(), at + 1 + rng() % 8); ++k) b[k] = std::uint8_t(rng());
        if (b == original) continue;
    }
    try {
      decodeAll(b, name);
      ADD_FAILURE() << name << ": corruption " << i << " at byte " << at << " was accepted";
    } catch (const DataError& e) {
      EXPECT_EQ(e.code(), ExitCode::data);
      ++detected;
    }
  }
  EXPECT_GT(detected, 9900);
}

}  // namespace
}  // namespace mmm
