// mmm-merge and packets (issue 6), property tests over random libraries from random trajectories:
// merge is idempotent, commutative and associative; the merged frontiers and SFI are those of one
// library built from all the polytopes (and the frontiers survive a brute-force test); a packet
// brings its peer to the full merge, twice changes nothing; the packed polytopes decode to the same
// records; forged, corrupted and out-of-order packets are refused.
#include <gtest/gtest.h>

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "core/error.hpp"
#include "formats/container.hpp"
#include "formats/packet.hpp"
#include "formats/records.hpp"
#include "freespace/cast_polytope.hpp"
#include "frontier/environment_library.hpp"
#include "merge/library_merge.hpp"
#include "scenes.hpp"
#include "sfi/super_frontier_information.hpp"
#include "sfi/viewpoints.hpp"

namespace mmm {
namespace {

using formats::LibraryFile;
using formats::PacketFile;
using formats::PolytopeRecord;

Bytes bytesOf(const LibraryFile& f) { return formats::writeLibraryFile(f); }

LibraryFile merged(const std::vector<LibraryFile>& libs, std::optional<std::uint32_t> owner = 0,
                   const std::vector<PacketFile>& packets = {}, merge::MergeReport* report = nullptr) {
  std::vector<merge::NamedLibrary> in;
  for (std::size_t i = 0; i < libs.size(); ++i) in.push_back({libs[i], "lib" + std::to_string(i)});
  std::vector<merge::NamedPacket> ps;
  for (std::size_t i = 0; i < packets.size(); ++i) ps.push_back({packets[i], "packet" + std::to_string(i)});
  merge::MergeOptions o;
  o.owner = owner;
  return merge::mergeLibraries(in, ps, o, report);
}

// The SFI of `lib` from scratch (what merge promises): clusters, then viewpoints in its own free space.
formats::SfiRecords sfiFromScratch(const frontier::EnvironmentLibrary& lib) {
  formats::SfiRecords s;
  sfi::updateClusters(s, lib.frontiers(), sfi::ClusteringOptions{});
  sfi::updateViewpoints(s, sfi::LibraryFreeSpace(lib), sfi::ViewpointOptions{}, lib.region()->min.z(), lib.region()->max.z(),
                        sfi::viewingElevationLimit(lib));
  return s;
}

// A robot's library as a robot builds it: polytopes added in the order given, a few at a time, the
// SFI kept up to date incrementally (mmm-frontier, mmm-cluster, mmm-viewpoint after each batch).
LibraryFile robotLibrary(std::uint32_t owner, const Box3& region, const std::vector<PolytopeRecord>& polytopes) {
  frontier::EnvironmentLibrary lib(owner, region);
  formats::SfiRecords s;
  std::vector<frontier::FrontierFacet> before;
  for (std::size_t i = 0; i < polytopes.size(); ++i) {
    lib.add(polytopes[i]);
    if (i % 3 != 2 && i + 1 != polytopes.size()) continue;
    const auto after = lib.frontiers();
    if (s.has_clusters) sfi::reconcile(s, before, after);
    sfi::updateClusters(s, after, sfi::ClusteringOptions{});
    sfi::updateViewpoints(s, sfi::LibraryFreeSpace(lib), sfi::ViewpointOptions{}, region.min.z(), region.max.z(), sfi::viewingElevationLimit(lib));
    before = after;
  }
  LibraryFile f = lib.toFile();
  f.sfi = s;
  return f;
}

struct Team {
  Box3 region;
  std::vector<std::vector<PolytopeRecord>> trajectories;  // robot r's polytopes, sequence 0..
  LibraryFile a, b, c;  // robot 0: its own and robot 1's first 3; robot 1: its own and robot 2's first 2; robot 2: its own
};

Team makeTeam(const test::Scene& sc, std::uint64_t seed) {
  Team t;
  t.region = sc.grid.bounds();
  for (std::uint32_t r = 0; r < 3; ++r) t.trajectories.push_back(test::trajectory(sc, seed * 31 + r, test::scaled(6, 3), r));
  std::mt19937_64 rng(seed);
  auto libraryOf = [&](std::uint32_t owner, std::uint32_t other, std::size_t prefix) {
    std::vector<PolytopeRecord> p = t.trajectories[owner];
    const auto& o = t.trajectories[other];
    p.insert(p.end(), o.begin(), o.begin() + std::ptrdiff_t(std::min(prefix, o.size())));
    std::shuffle(p.begin(), p.end(), rng);
    return robotLibrary(owner, t.region, p);
  };
  t.a = libraryOf(0, 1, 3);
  t.b = libraryOf(1, 2, 2);
  t.c = robotLibrary(2, t.region, t.trajectories[2]);
  return t;
}

// Every scene but room_scan2 (room_scan1 is the same kind of room); the sanitizer pass (a scaled
// run) takes a seeded world and fr_078 (a real scan).
std::vector<test::Scene> mergeScenes() {
  std::vector<test::Scene> out;
  std::size_t k = 0;
  for (const auto& sc : test::scenes()) {
    if (sc.name == "room_scan2.pcd") continue;
    if (test::testScale() >= 1 || k == 0) out.push_back(sc);  // the sanitizer pass: one scene
    ++k;
  }
  return out;
}

TEST(Merge, IdempotentCommutativeAssociativeAndEquivalent) {
  std::uint64_t seed = 1;
  for (const auto& sc : mergeScenes()) {
    SCOPED_TRACE(sc.name);
    const Team t = makeTeam(sc, seed++);
    const auto& [a, b, c] = std::tie(t.a, t.b, t.c);

    // Idempotent: merge(A, A) = A, byte for byte (incremental SFI included), and so for a merge result.
    EXPECT_EQ(bytesOf(merged({a, a}, std::nullopt)), bytesOf(a));
    const LibraryFile ab = merged({a, b});
    EXPECT_EQ(bytesOf(merged({ab, ab})), bytesOf(ab));

    // Commutative and associative: the same bytes whatever the order and grouping.
    const Bytes abc = bytesOf(merged({a, b, c}));
    EXPECT_EQ(bytesOf(merged({b, a})), bytesOf(ab));
    EXPECT_EQ(bytesOf(merged({c, b, a})), abc);
    EXPECT_EQ(bytesOf(merged({b, c, a})), abc);
    EXPECT_EQ(bytesOf(merged({ab, c})), abc);
    EXPECT_EQ(bytesOf(merged({a, merged({b, c})})), abc);
    EXPECT_EQ(bytesOf(merged({merged({a, c}), b})), abc);
    // A merge result holding everything absorbs its parts, in either position.
    const LibraryFile m = merged({a, b, c});
    EXPECT_EQ(bytesOf(merged({m, a})), abc);
    EXPECT_EQ(bytesOf(merged({b, m})), abc);

    // Equivalent: one library built from every polytope (in a random order) has the same
    // polytopes, version vector, frontiers and, from scratch, SFI.
    std::vector<PolytopeRecord> all;
    for (const auto& tr : t.trajectories) all.insert(all.end(), tr.begin(), tr.end());
    std::shuffle(all.begin(), all.end(), std::mt19937_64(seed));
    frontier::EnvironmentLibrary single(0, t.region);
    for (const auto& p : all) single.add(p);
    const LibraryFile s = single.toFile();
    EXPECT_EQ(m.polytopes.size(), all.size());
    EXPECT_EQ(m.versions, s.versions);
    ASSERT_EQ(m.frontiers, s.frontiers);
    EXPECT_GT(m.frontiers.size(), 0u);
    EXPECT_EQ(m.sfi, sfiFromScratch(single));
    EXPECT_TRUE(m.sfi.has_viewpoints);
    // ... and merged frontiers lie inside no other polytope, by brute force (every third: issue 4's
    // tests hold the whole live set to brute force; here the single library is the reference).
    for (std::size_t i = 0; i < m.frontiers.size(); i += 3) {
      const auto& f = m.frontiers[i];
      ASSERT_FALSE(single.containsByBruteForce(f.centre, std::make_pair(f.robot, f.sequence)));
    }
    // The merged file reads back.
    EXPECT_NO_THROW(formats::readLibraryFile(formats::parseContainer(abc, "abc.mmm"), "abc.mmm"));
  }
}

TEST(Merge, PacketsBringThePeerToTheFullMerge) {
  std::uint64_t seed = 100;
  const auto all = mergeScenes();
  for (std::size_t k = 0; k < all.size(); ++k) {
    // Seeded worlds, the first and every other map (the rest: same kinds of maps as those tried).
    const auto& sc = all[k];
    if (test::testScale() >= 1 && k > 2 && k % 2 == 0) continue;
    SCOPED_TRACE(sc.name);
    const Team t = makeTeam(sc, seed++);
    const std::vector<const LibraryFile*> libs = {&t.a, &t.b, &t.c};
    int pairs = 0;
    for (const auto* from : libs)
      for (const auto* to : libs) {
        if (from == to) continue;
        PacketFile made = merge::makePacket(*from, to->versions, to->header.owner);
        // Every other packet with the scene's voxel grid (ZPVX), the rest without (ZPLY).
        if (++pairs % 2) made.voxels = freespace::voxelFacesOf(sc.grid, test::testOptions().margin);
        // Through bytes, as on the wire.
        const Bytes wire = formats::writePacketFile(made);
        const PacketFile p = formats::readPacketFile(formats::parseContainer(wire, "p.mmm"), "p.mmm");
        ASSERT_EQ(p.polytopes.size(), made.polytopes.size());
        for (std::size_t i = 0; i < p.polytopes.size(); ++i)
          ASSERT_EQ(formats::encodePolytope(p.polytopes[i]), formats::encodePolytope(made.polytopes[i]));
        merge::MergeReport rep;
        const LibraryFile applied = merged({*to}, to->header.owner, {p}, &rep);
        EXPECT_EQ(bytesOf(applied), bytesOf(merged({*to, *from}, to->header.owner)));
        EXPECT_EQ(rep.packets_applied, 1u);
        // Twice: nothing changes, and the replay is reported.
        const LibraryFile again = merged({applied}, std::nullopt, {p}, &rep);
        EXPECT_EQ(bytesOf(again), bytesOf(applied));
        EXPECT_FALSE(rep.changed);
        EXPECT_EQ(rep.packets_ignored, 1u);
        // The packet is far smaller than the polytopes it carries (3.7x in the worst map, fr_078 with its unknown space).
        Bytes plain;
        for (const auto& q : made.polytopes) {
          const Bytes e = formats::encodePolytope(q);
          plain.insert(plain.end(), e.begin(), e.end());
        }
        if (!made.polytopes.empty()) {
          EXPECT_LT(wire.size() * 3, plain.size());
        }
      }
    // Two packets that build on each other apply in either order given.
    const PacketFile pa = merge::makePacket(t.a, t.b.versions);
    const LibraryFile ba = merged({t.b}, 1, {pa});
    const PacketFile pc = merge::makePacket(t.c, ba.versions);
    const Bytes want = bytesOf(merged({t.b, t.a, t.c}, 1));
    EXPECT_EQ(bytesOf(merged({t.b}, 1, {pc, pa})), want);
    EXPECT_EQ(bytesOf(merged({t.b}, 1, {pa, pc})), want);
  }
}

// A packet applied in memory (applyPackets: the simulator's robots) leaves the bytes the file merge
// gives, whether the polytopes are rebuilt from their rays or shared with another library that built
// them; a polytope offered for another record is not used.
TEST(Merge, InMemoryApplyEqualsTheFileMergeWithOrWithoutBuiltPolytopes) {
  const auto sc = mergeScenes().front();
  const Team t = makeTeam(sc, 7);
  auto sender = frontier::EnvironmentLibrary::fromFile(t.a, "a");
  for (std::size_t i = 0; i < sender.size(); ++i) sender.polytope(i);  // built, as a robot's own are
  const PacketFile p = merge::makePacket(t.a, t.b.versions, t.b.header.owner);
  ASSERT_FALSE(p.polytopes.empty());
  const Bytes want = bytesOf(merged({t.b}, t.b.header.owner, {p}));
  std::size_t copied = 0, wrong_offered = 0;
  const merge::BuiltPolytopes from_sender = [&](const PolytopeRecord& r) {
    auto q = sender.builtPolytope(r.robot, r.sequence);
    copied += q.polytope != nullptr;
    return q;
  };
  const merge::BuiltPolytopes wrong = [&](const PolytopeRecord&) {
    ++wrong_offered;
    return sender.builtPolytope(sender.record(0).robot, sender.record(0).sequence);
  };
  for (const auto* built : {static_cast<const merge::BuiltPolytopes*>(nullptr), &from_sender, &wrong}) {
    auto lib = frontier::EnvironmentLibrary::fromFile(t.b, "b");
    formats::SfiRecords s = t.b.sfi;
    const auto rep = merge::applyPackets(lib, s, {{p, "p"}}, "b", built ? *built : merge::BuiltPolytopes{});
    EXPECT_TRUE(rep.changed);
    LibraryFile f = lib.toFile();
    f.sfi = s;
    EXPECT_EQ(bytesOf(f), want) << (built == &wrong ? "offered the wrong polytopes" : built ? "shared" : "rebuilt");
    // Shared, not copied: the sender's own polytope and MeshTable objects, exactly when this record's
    // own polytope was offered.
    for (const auto& rec : p.polytopes) {
      const auto mine = lib.builtPolytope(rec.robot, rec.sequence), theirs = sender.builtPolytope(rec.robot, rec.sequence);
      ASSERT_TRUE(mine.polytope && mine.table);
      const bool offered = built == &from_sender || (built == &wrong && rec == sender.record(0));
      EXPECT_EQ(mine.polytope == theirs.polytope && mine.table == theirs.table, offered);
    }
  }
  EXPECT_GT(copied, 0u);
  EXPECT_GT(wrong_offered, 1u);
}

// sameMergedSfi (robots of one meeting share the SFI computation by it): true for the same polytopes
// reached in another order, and then the SFI a merge leaves is the same; false when a polytope or
// the parameters differ.
TEST(Merge, SameMergedSfiOnlyForTheSameContentAndParameters) {
  const auto sc = mergeScenes().front();
  const Team t = makeTeam(sc, 9);
  const auto whole = frontier::EnvironmentLibrary::fromFile(merged({t.a, t.b}, 0), "a+b");
  auto other = frontier::EnvironmentLibrary::fromFile(t.b, "b");  // the same, reached from b's side
  formats::SfiRecords s_other = t.b.sfi;
  merge::applyPackets(other, s_other, {{merge::makePacket(t.a, t.b.versions), "p"}}, "b");
  const formats::SfiRecords& s = t.a.sfi;
  ASSERT_TRUE(s.has_clusters && s.has_viewpoints);
  auto keys = [](const frontier::EnvironmentLibrary& l) {
    std::vector<std::uint64_t> out;
    for (std::size_t i = 0; i < l.size(); ++i) out.push_back(formats::polytopeKey(l.record(i).robot, l.record(i).sequence));
    return out;
  };
  ASSERT_NE(keys(whole), keys(other)) << "the two hold their polytopes in the same order: nothing tested";
  EXPECT_TRUE(merge::sameMergedSfi(whole, s, other, t.b.sfi));
  EXPECT_EQ(merge::mergedSfi(whole, s, "a+b"), merge::mergedSfi(other, t.b.sfi, "b"));
  const auto a = frontier::EnvironmentLibrary::fromFile(t.a, "a");
  EXPECT_FALSE(merge::sameMergedSfi(whole, s, a, s)) << "a lacks b's polytopes";
  auto k = s;
  k.cluster_parameters.k += 1;
  EXPECT_FALSE(merge::sameMergedSfi(whole, s, other, k));
  auto v = s;
  v.viewpoint_parameters.map_checked = 1 - v.viewpoint_parameters.map_checked;  // (a merge zeroes it: no matter)
  EXPECT_TRUE(merge::sameMergedSfi(whole, s, other, v));
  EXPECT_FALSE(merge::sameMergedSfi(whole, s, other, formats::SfiRecords{}));
  EXPECT_TRUE(merge::sameMergedSfi(whole, {}, other, {}));
}

// A merge keeps the first library's voxel grid (VGRD), like its owner, else the first another names;
// packets do not change it. It shapes only the packets the library sends.
TEST(Merge, TheVoxelGridIsTheFirstLibrarysElseTheFirstNamed) {
  const auto& sc = test::scenes().front();
  Team t = makeTeam(sc, 11);
  const formats::VoxelFaces g{Vec3(0.05, 0, 0), 0.1, 0.2}, h{Vec3::Zero(), 0.2, 0.4};
  auto merged = [](const std::vector<std::pair<LibraryFile, std::string>>& in) {
    std::vector<merge::NamedLibrary> libs;
    for (const auto& [f, name] : in) libs.push_back({f, name});
    return merge::mergeLibraries(libs, {}).voxels;
  };
  t.b.voxels = g;
  t.c.voxels = h;
  EXPECT_FALSE(merged({{t.a, "a"}}).has_value());
  ASSERT_TRUE(merged({{t.a, "a"}, {t.b, "b"}}).has_value());
  EXPECT_EQ(merged({{t.a, "a"}, {t.b, "b"}})->origin, g.origin);
  EXPECT_EQ(merged({{t.b, "b"}, {t.c, "c"}})->resolution, g.resolution);
  EXPECT_EQ(merged({{t.c, "c"}, {t.b, "b"}})->resolution, h.resolution);
  // A packet from a library with a grid, applied to one without: still none; and it carries the grid.
  const auto p = merge::makePacket(t.b, t.a.versions, 0);
  ASSERT_TRUE(p.voxels.has_value());
  EXPECT_EQ(p.voxels->origin, g.origin);
  const formats::PacketFile back = formats::readPacketFile(formats::parseContainer(formats::writePacketFile(p), "p.mmm"), "p.mmm");
  EXPECT_EQ(back.layout, formats::kPackedCrossingPolytopesChunk);
  EXPECT_FALSE(merge::mergeLibraries({{t.a, "a"}}, {{back, "p.mmm"}}).voxels.has_value());
}

TEST(Merge, RefusesWhatWouldCorruptTheLibrary) {
  const auto& sc = test::scenes().front();
  const Team t = makeTeam(sc, 7);
  auto refused = [](const std::function<void()>& f, const std::string& what) {
    try {
      f();
      ADD_FAILURE() << "accepted: " << what;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  // A packet made for a peer holding more than this library: applying it would leave a gap.
  frontier::EnvironmentLibrary small(1, t.region);
  small.add(t.trajectories[1][0]);
  const LibraryFile y = small.toFile();
  const PacketFile ahead = merge::makePacket(t.b, {{1, 3}});
  refused([&] { merged({y}, std::nullopt, {ahead}); }, "was made for a library holding robot 1's polytopes up to sequence 3");
  // Another exploration's region.
  LibraryFile other = t.a;
  other.header.region.max.x() += 1;
  refused([&] { merged({t.b, other}); }, "exploration region");
  // Two different polytopes under one (robot, sequence).
  LibraryFile forged = t.a;
  forged.polytopes[0].stamp += 1;
  refused([&] { merged({t.a, forged}); }, "differs from the one with the same robot and sequence");
  // Other clustering parameters.
  LibraryFile reclustered = t.b;
  reclustered.sfi.cluster_parameters.k = 7;
  refused([&] { merged({t.a, reclustered}); }, "clustered with other parameters");
}

// The packed form is lossless for any record, not only castPolytope's: random patterns, random
// refinement parents, random ranges and bits.
TEST(Packet, PackedPolytopesDecodeToTheSameRecords) {
  std::mt19937_64 rng(5);
  std::vector<PolytopeRecord> recs;
  for (int n = 0; n < 60; ++n) {
    PolytopeRecord p;
    p.robot = std::uint32_t(rng() % 4);
    p.sequence = std::uint32_t(n);
    p.stamp = double(n) * 0.5;
    p.origin = Vec3(double(rng() % 1000) / 10, double(rng() % 1000) / 10, 1.0);
    p.pattern.range = float(1 + rng() % 20);
    p.pattern.fov_h = (rng() % 2) ? 360.0f : float(30 + rng() % 300);
    p.pattern.yaw = float(rng() % 600) / 100.0f - 3.0f;
    p.pattern.rings = std::uint16_t(1 + rng() % 4);
    p.pattern.rays_h = std::uint16_t(1 + rng() % 50);
    p.pattern.rays_v = std::uint16_t(1 + rng() % 9);
    p.pattern.z_min = 0.0f;
    p.pattern.z_max = 3.0f;
    p.quantum = (rng() % 2) ? 0.01f : 0.003f;
    const std::uint32_t base = p.pattern.baseRays();
    const std::uint32_t extra = std::uint32_t(rng() % (base + 1));
    for (std::uint32_t e = 0; e < extra; ++e) {
      const std::uint32_t upto = base + e;
      std::uint32_t a = std::uint32_t(rng() % upto), b = std::uint32_t(rng() % upto);
      if (a == b) b = (a + 1) % upto;
      if (a == b) continue;  // a single earlier ray: no pair
      p.extra.push_back({a, b});
    }
    const auto offsets = formats::sampleOffsets(p);
    for (const auto& s : offsets) {
      const double len = formats::maxRayLength(p, s.normalized());
      const bool hit = rng() % 3 == 0;
      const double frac = hit ? double(rng() % 1000) / 1000 : (rng() % 4 ? 1.0 : double(rng() % 1000) / 1000);
      p.range.push_back(std::uint16_t(std::floor(std::min(len * frac, 65535 * double(p.quantum)) / p.quantum)));
      p.obstacle.push_back(hit ? 1 : 0);
    }
    recs.push_back(std::move(p));
  }
  const Bytes packed = formats::packPolytopes(recs);
  const auto back = formats::unpackPolytopes(packed, "packed", 0);
  ASSERT_EQ(back.size(), recs.size());
  for (std::size_t i = 0; i < recs.size(); ++i) ASSERT_EQ(formats::encodePolytope(back[i]), formats::encodePolytope(recs[i])) << i;
  EXPECT_EQ(formats::unpackPolytopes(formats::packPolytopes({}), "empty", 0).size(), 0u);
  // With voxel grids (ZPVC and ZPVX) that have nothing to do with these ranges: the same records.
  for (const formats::VoxelFaces& g : {formats::VoxelFaces{Vec3(0, 0, 0), 0.1, 0.2}, formats::VoxelFaces{Vec3(-3.7, 2.01, -1), 0.013, 0},
                                      formats::VoxelFaces{Vec3(1e8, -1e8, 5), 99.5, 10}, formats::VoxelFaces{Vec3(0.5, 0, -1e9), 1e-4, 0.3}})
    for (const formats::ChunkType layout : {formats::kPackedCrossingPolytopesChunk, formats::kPackedVoxelPolytopesChunk}) {
      std::optional<formats::VoxelFaces> read;
      const auto faced = formats::unpackPolytopes(formats::packPolytopes(recs, g, layout), "faced", 0, layout, &read);
      ASSERT_EQ(faced.size(), recs.size());
      for (std::size_t i = 0; i < recs.size(); ++i) ASSERT_EQ(formats::encodePolytope(faced[i]), formats::encodePolytope(recs[i])) << i;
      ASSERT_TRUE(read);
      EXPECT_EQ(read->origin, g.origin);
      EXPECT_EQ(read->resolution, g.resolution);
      EXPECT_EQ(read->margin, g.margin);
    }
}

// A packed-polytope payload (of `layout`) that unpackPolytopes must refuse with a message holding
// `what`, naming the file.
void expectRefused(const Bytes& payload, const std::string& what, formats::ChunkType layout = formats::kPackedPolytopesChunk) {
  try {
    formats::unpackPolytopes(payload, "forged.mmm", 0, layout);
    ADD_FAILURE() << "accepted: " << what;
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("forged.mmm"), std::string::npos) << e.what();
  }
}

// ZPVX: the ranges of rays that stopped at a voxel, predicted from the voxel faces their neighbours
// entered (the sender's map's grid), are the same polytopes in fewer bytes than ZPLY's; ZPVC, the
// same ranges as voxel-boundary crossings where that is smaller, in fewer bytes again; a grid that
// is not the map's (shifted, another voxel size, no margin) costs bytes, never the polytopes.
TEST(Packet, VoxelFacesPackTheSamePolytopesInFewerBytes) {
  for (const auto& sc : test::scenes()) {
    SCOPED_TRACE(sc.name);
    std::vector<PolytopeRecord> recs;
    for (std::uint32_t r = 0; r < 2; ++r) {
      const auto t = test::trajectory(sc, 40 + r, test::scaled(6, 3), r);
      recs.insert(recs.end(), t.begin(), t.end());
    }
    const double s = sc.grid.resolution();
    const formats::VoxelFaces right = *freespace::voxelFacesOf(sc.grid, test::testOptions().margin);  // as the rays were cast
    const std::size_t zply = formats::packPolytopes(recs).size();
    std::size_t sizes[4] = {0, 0, 0, 0};
    const formats::VoxelFaces grids[4] = {right, {sc.grid.origin() + Vec3::Constant(0.37 * s), s, 2 * s}, {sc.grid.origin(), 1.5 * s, 3 * s},
                                          {sc.grid.origin(), s, 0}};
    std::size_t zpvc[4] = {0, 0, 0, 0};
    for (int g = 0; g < 4; ++g)
      for (const formats::ChunkType layout : {formats::kPackedVoxelPolytopesChunk, formats::kPackedCrossingPolytopesChunk}) {
        const Bytes packed = formats::packPolytopes(recs, grids[g], layout);
        (layout == formats::kPackedVoxelPolytopesChunk ? sizes : zpvc)[g] = packed.size();
        const auto back = formats::unpackPolytopes(packed, "faced", 0, layout);
        ASSERT_EQ(back.size(), recs.size());
        for (std::size_t i = 0; i < recs.size(); ++i) ASSERT_EQ(formats::encodePolytope(back[i]), formats::encodePolytope(recs[i])) << g << " " << i;
      }
    std::printf("%s: ZPLY %zu bytes, ZPVX with the map's grid %zu (%.0f%%), ZPVC %zu (%.0f%%); ZPVX / ZPVC shifted %zu / %zu, coarser %zu / %zu, without "
                "the margin %zu / %zu\n",
                sc.name.c_str(), zply, sizes[0], 100.0 * double(sizes[0]) / double(zply), zpvc[0], 100.0 * double(zpvc[0]) / double(zply), sizes[1],
                zpvc[1], sizes[2], zpvc[2], sizes[3], zpvc[3]);
    EXPECT_LT(sizes[0], zply);
    EXPECT_LT(zpvc[0], sizes[0]);
    if (sc.name.rfind("world", 0) == 0) {
      EXPECT_LT(double(sizes[0]), 0.9 * double(zply));
    }
    for (int g = 1; g < 4; ++g) {
      EXPECT_LT(double(sizes[g]), 1.15 * double(zply)) << g;
      EXPECT_LT(double(zpvc[g]), 1.15 * double(zply)) << g;
    }
  }
}

// ZPVC's values of a ray, as its coder walks them (up and down), are those of a brute-force list of
// every voxel-boundary crossing along the ray (SPEC.md, "ZPVC"): on the map's grid, on grids far off,
// with no margin, and with voxels so small that several crossings fall in one quantum.
TEST(Packet, CrossingValuesAreEveryVoxelBoundaryTheRayCrosses) {
  const auto& sc = test::scenes().front();
  const auto recs = test::trajectory(sc, 7, 2, 0);
  std::mt19937 rng(5);
  const formats::VoxelFaces grids[] = {*freespace::voxelFacesOf(sc.grid, test::testOptions().margin),
                                       {Vec3(-3.71, 2.013, -1.1), 0.013, 0},
                                       {Vec3(1e8, -1e8, 5), 0.5, 10},
                                       {Vec3(0.5, 0.25, -7), 1e-4, 0.3},
                                       {Vec3(1e9, 1e9, -1e9), 0.1, 0.2}};
  std::size_t rays = 0, values = 0;
  for (const auto& rec : recs) {
    const auto offsets = formats::sampleOffsets(rec);
    for (const auto& g : grids)
      for (int n = 0; n < (g.resolution < 1e-3 ? 4 : 40); ++n) {
        const std::uint32_t i = std::uint32_t(rng() % rec.range.size());
        const Vec3 u = offsets[i] / offsets[i].norm();
        const double q = rec.quantum, full = std::floor(formats::maxRayLength(rec, u) / q);
        const std::int64_t cap = std::int64_t(std::min(full, 65535.0));
        std::vector<std::int64_t> expected;
        for (int a = 0; a < 3; ++a) {
          if (!(std::abs(u[a]) >= 1e-9)) continue;
          const double reach = double(cap + 2) * q + g.margin;
          const double c0 = (rec.origin[a] - g.origin[a]) / g.resolution, c1 = (rec.origin[a] + reach * u[a] - g.origin[a]) / g.resolution;
          for (double c = std::floor(std::min(c0, c1)) - 2; c <= std::ceil(std::max(c0, c1)) + 2; ++c) {
            const double t = (g.origin[a] + c * g.resolution - rec.origin[a]) / u[a];
            if (!(t > 0)) continue;
            const double x = std::floor((t - g.margin) / q);
            if (x >= 0 && x <= double(cap)) expected.push_back(std::int64_t(x));
          }
        }
        if (!rec.obstacle[i]) expected.push_back(cap);
        std::sort(expected.begin(), expected.end());
        expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
        ASSERT_EQ(formats::crossingValues(rec, g, i), expected) << "ray " << i << ", voxel " << g.resolution;
        std::reverse(expected.begin(), expected.end());
        ASSERT_EQ(formats::crossingValues(rec, g, i, true), expected) << "ray " << i << ", voxel " << g.resolution;
        ++rays;
        values += expected.size();
      }
  }
  std::printf("%zu rays, %zu crossing values, each list as the brute force's\n", rays, values);
  EXPECT_GT(values, 1000u);
}

// A map whose grid no file can name (voxels below 1e-4 m, or over 5 m with the default margin of
// two voxels: a margin beyond 10 m) gets none: its files and packets go without it (ZPLY), rather
// than a writer's error.
TEST(Packet, GridsNoFileCanNameAreLeftOut) {
  const map::VoxelGrid coarse(Vec3::Zero(), 6.0, map::Index3(2, 2, 1), map::Occupancy::free);
  EXPECT_FALSE(freespace::voxelFacesOf(coarse, -1).has_value());
  ASSERT_TRUE(freespace::voxelFacesOf(coarse, 1.0).has_value());
  EXPECT_EQ(freespace::voxelFacesOf(coarse, 1.0)->margin, 1.0);
  const map::VoxelGrid fine(Vec3::Zero(), 5e-5, map::Index3(2, 2, 2), map::Occupancy::free);
  EXPECT_FALSE(freespace::voxelFacesOf(fine, 0.2).has_value());
  const map::VoxelGrid usual(Vec3(1, 2, 3), 0.1, map::Index3(2, 2, 2), map::Occupancy::free);
  ASSERT_TRUE(freespace::voxelFacesOf(usual, -1).has_value());
  EXPECT_EQ(freespace::voxelFacesOf(usual, -1)->margin, 0.2);
  EXPECT_EQ(freespace::voxelFacesOf(usual, -1)->origin, Vec3(1, 2, 3));
}

// A ZPVX grid no reader can predict with is refused, naming the place.
TEST(Packet, ForgedVoxelGridsAreRefused) {
  const auto& sc = test::scenes().front();
  const auto traj = test::trajectory(sc, 3, 2, 0);
  const Bytes good = formats::packPolytopes(traj, formats::VoxelFaces{sc.grid.origin(), sc.grid.resolution(), 0.2});
  auto refused = [&](std::size_t field, double value, const std::string& what) {
    Bytes b = good;
    std::memcpy(b.data() + 8 * field, &value, 8);
    expectRefused(b, what, formats::kPackedVoxelPolytopesChunk);
  };
  refused(0, std::nan(""), "origin");
  refused(2, 2e9, "origin");
  refused(3, 0.0, "voxel size");
  refused(3, -0.1, "voxel size");
  refused(3, std::numeric_limits<double>::infinity(), "voxel size");
  refused(4, -0.01, "margin");
  refused(4, 11.0, "margin");
  refused(4, std::nan(""), "margin");
  // Cut inside the grid: too few bytes for it.
  EXPECT_THROW(formats::unpackPolytopes(ByteSpan(good.data(), 30), "forged.mmm", 0, formats::kPackedVoxelPolytopesChunk), DataError);
  // A writer given such a grid refuses it (a programming error, not data).
  EXPECT_THROW(formats::packPolytopes(traj, formats::VoxelFaces{Vec3::Zero(), 0, 0}), Error);
}

// Payloads with valid CRCs but impossible content are refused without allocating what they declare.
TEST(Packet, ForgedPayloadsAreRefused) {
  const auto& sc = test::scenes().front();
  const auto traj = test::trajectory(sc, 3, 2, 0);
  auto header = [](std::uint32_t count, std::uint32_t size, std::size_t tail) {
    Bytes b(8 + tail, 0);
    std::memcpy(b.data(), &count, 4);
    std::memcpy(b.data() + 4, &size, 4);
    return b;
  };
  expectRefused(header(1000000000u, 100, 92), "more than the limit");
  expectRefused(header(1000, 1000000000u, 92), "impossible for deflate");
  expectRefused(header(1, 100, 20), "deflate stream is corrupt");
  Bytes good = formats::packPolytopes(traj);
  Bytes shorter = good;
  std::uint32_t size;
  std::memcpy(&size, good.data() + 4, 4);
  size -= 1;
  std::memcpy(shorter.data() + 4, &size, 4);
  expectRefused(shorter, "packed polytopes");
  Bytes fewer = good;
  const std::uint32_t one = 1;
  std::memcpy(fewer.data(), &one, 4);
  expectRefused(fewer, "bytes after the last packed polytope");
  Bytes cut(good.begin(), good.end() - 3);
  expectRefused(cut, "deflate stream");
  // A packet whose polytope lies outside [base, head): refused on reading.
  PacketFile p;
  p.sender.bounded = false;
  p.head = {{0, 1}};
  p.polytopes = {traj[1]};  // sequence 1, beyond head
  const Bytes wire = formats::writePacketFile(p);
  EXPECT_THROW(formats::readPacketFile(formats::parseContainer(wire, "p.mmm"), "p.mmm"), DataError);
  // A library is not a packet.
  const Bytes lib = formats::writeLibraryFile(frontier::EnvironmentLibrary().toFile());
  EXPECT_THROW(formats::readPacketFile(formats::parseContainer(lib, "l.mmm"), "l.mmm"), DataError);
}

// ZPLY finds castPolytope's refinement rays again by replaying the refinement rule on the ranges it
// has decoded: every one of them when no safety round pulled a range in or added a ray (two
// implementations of one order: castPolytope numbers level by level, the replay walks depth first),
// and with the safety rounds, all that the rounds did not add or change; the rest travel as parents.
TEST(Packet, RefinementRaysAreFoundAgainByTheRule) {
  std::size_t scenes = 0, found = 0, refinement = 0;
  for (const auto& sc : test::scenes()) {
    ++scenes;
    for (const auto& pose : sc.poses) {
      for (int rounds : {0, 3}) {
        freespace::StarOptions o = test::testOptions();
        o.safety_rounds = rounds;
        for (int depth : {0, 2, 5, 8}) {
          o.refine_depth = depth;
          const auto rec = freespace::castPolytope(sc.grid, sc.name, pose, 0.3, o, {0, 0, 0.0});
          const std::uint32_t n = formats::raysFoundByRefinementRule(rec);
          ASSERT_LE(n, rec.extra.size());
          if (rounds == 0) {
            EXPECT_EQ(n, rec.extra.size()) << sc.name << " depth " << depth;
          }
          found += n;
          refinement += rec.extra.size();
          // And the packed form is lossless either way.
          const auto back = formats::unpackPolytopes(formats::packPolytopes({rec}), "packed", 0);
          ASSERT_EQ(back.size(), 1u);
          EXPECT_EQ(formats::encodePolytope(back[0]), formats::encodePolytope(rec)) << sc.name;
        }
      }
    }
  }
  ASSERT_GT(refinement, 0u);
  RecordProperty("refinement_rays", int(refinement));
  RecordProperty("found_by_the_rule", int(found));
  std::printf("refinement rays found again by the rule: %zu of %zu, over %zu scenes\n", found, refinement, scenes);
}

// An old packet reads to the same content as the same PacketFile written today: `old_name` was
// written by an earlier writer (`minor`, as `layout`) from the PacketFile that tests/samples.hpp
// writes as `new_name` (of `new_layout`).
void expectOldPacketReadsAsTodays(const std::string& old_name, int minor, formats::ChunkType layout, const std::string& new_name,
                                  formats::ChunkType new_layout) {
  SCOPED_TRACE(old_name);
  const auto dir = test::fs::path(MMM_SOURCE_DIR) / "formats" / "samples";
  const Bytes old_bytes = test::slurpBytes(dir / old_name), new_bytes = test::slurpBytes(dir / new_name);
  const auto old_c = formats::parseContainer(old_bytes, old_name), new_c = formats::parseContainer(new_bytes, new_name);
  EXPECT_EQ(old_c.minor, minor);
  EXPECT_EQ(new_c.minor, formats::kMinor);
  ASSERT_TRUE(std::any_of(old_c.chunks.begin(), old_c.chunks.end(), [&](const auto& c) { return c.type == layout; }));
  ASSERT_TRUE(std::any_of(new_c.chunks.begin(), new_c.chunks.end(), [&](const auto& c) { return c.type == new_layout; }));
  const auto a = formats::readPacketFile(old_c, old_name), b = formats::readPacketFile(new_c, new_name);
  ASSERT_EQ(a.polytopes.size(), b.polytopes.size());
  ASSERT_FALSE(a.polytopes.empty());
  for (std::size_t i = 0; i < a.polytopes.size(); ++i) EXPECT_EQ(a.polytopes[i], b.polytopes[i]) << i;
  EXPECT_EQ(a.head, b.head);
  EXPECT_EQ(a.base, b.base);
  EXPECT_EQ(a.recipient, b.recipient);
  EXPECT_EQ(a.voxels.has_value(), b.voxels.has_value());
}

// A 1.3 packet (ZPOL: every refinement ray's parents coded) still reads, to the same content as the
// same packet written today (ZPLY): formats/samples/packet-1.3.mmm was written by the 1.3 writer.
TEST(Packet, A13PacketReadsAsTodaysDoes) {
  expectOldPacketReadsAsTodays("packet-1.3.mmm", 3, formats::kPackedPolytopes13Chunk, "packet.mmm", formats::kPackedPolytopesChunk);
}

// A 1.5 packet with the sender's voxel grid (ZPVX) still reads, to the same content as today's
// (ZPVC): formats/samples/packet-1.5.mmm is the 1.5 writer's packet-voxels.mmm.
TEST(Packet, A15PacketReadsAsTodaysDoes) {
  expectOldPacketReadsAsTodays("packet-1.5.mmm", 5, formats::kPackedVoxelPolytopesChunk, "packet-voxels.mmm",
                               formats::kPackedCrossingPolytopesChunk);
}

// A ZPLY stream forged section by section (valid deflate, impossible content) is refused with the
// place named.
// The inflated stream of a packed-polytope payload whose count and size start at byte `at` (0 for
// ZPLY, 40 for ZPVX).
Bytes inflatedStream(const Bytes& payload, std::size_t at) {
  std::uint32_t size;
  std::memcpy(&size, payload.data() + at + 4, 4);
  Bytes raw(size);
  z_stream z{};
  EXPECT_EQ(inflateInit2(&z, -15), Z_OK);
  z.next_in = const_cast<Bytef*>(payload.data() + at + 8);
  z.avail_in = uInt(payload.size() - at - 8);
  z.next_out = raw.data();
  z.avail_out = uInt(raw.size());
  EXPECT_EQ(inflate(&z, Z_FINISH), Z_STREAM_END);
  inflateEnd(&z);
  return raw;
}

// The LEB128 integer at `at` in an inflated stream; `at` moves past it.
std::uint64_t lebAt(const Bytes& raw, std::size_t& at) {
  std::uint64_t v = 0;
  for (int shift = 0;; shift += 7) {
    const std::uint8_t b = raw.at(at++);
    v |= std::uint64_t(b & 0x7f) << shift;
    if (!(b & 0x80)) return v;
  }
}

// An inflated stream of one polytope deflated and framed as packPolytopes frames it, after `prefix`
// (ZPVX's grid, or nothing).
Bytes framedStream(const Bytes& stream, const Bytes& prefix = {}) {
  uLongf n = compressBound(uLong(stream.size()));
  Bytes z(n);
  z_stream zs{};
  deflateInit2(&zs, 9, Z_DEFLATED, -15, 9, Z_DEFAULT_STRATEGY);
  zs.next_in = const_cast<Bytef*>(stream.data());
  zs.avail_in = uInt(stream.size());
  zs.next_out = z.data();
  zs.avail_out = uInt(z.size());
  deflate(&zs, Z_FINISH);
  z.resize(zs.total_out);
  deflateEnd(&zs);
  // Sized first and filled by memcpy (GCC 12 warns falsely of insert() after an 8-byte vector).
  Bytes out(prefix.size() + 8 + z.size());
  if (!prefix.empty()) std::memcpy(out.data(), prefix.data(), prefix.size());
  const std::uint32_t counts[2] = {1, std::uint32_t(stream.size())};
  std::memcpy(out.data() + prefix.size(), counts, 8);
  std::memcpy(out.data() + prefix.size() + 8, z.data(), z.size());
  return out;
}

TEST(Packet, ForgedZplySectionsAreRefused) {
  const auto& sc = test::scenes().front();
  const auto rec = test::trajectory(sc, 3, 1, 0).front();
  ASSERT_FALSE(rec.extra.empty());
  const Bytes good = formats::packPolytopes({rec});
  // The inflated stream, and its fields: head, depth, the four section sizes, the sections.
  const Bytes raw = inflatedStream(good, 0);
  std::size_t at = 89;
  std::uint64_t sizes[4];
  for (auto& x : sizes) x = lebAt(raw, at);
  const std::size_t rays = rec.range.size(), bits = (rays + 7) / 8;
  ASSERT_EQ(at + sizes[0] + sizes[1] + bits + sizes[2] + sizes[3], raw.size());
  Bytes section[5];
  std::size_t from = at;
  for (int k = 0; k < 5; ++k) {
    const std::size_t n = k == 2 ? bits : sizes[k < 2 ? k : k - 1];
    section[k].assign(raw.begin() + std::ptrdiff_t(from), raw.begin() + std::ptrdiff_t(from + n));
    from += n;
  }
  ASSERT_FALSE(section[0].empty());
  // Rebuilt from (possibly changed) parts, deflated and framed as packPolytopes frames it.
  auto build = [&](std::uint8_t depth, const std::array<Bytes, 5>& parts, std::array<std::uint64_t, 4> declared) {
    Bytes s(raw.begin(), raw.begin() + 88);
    s.push_back(depth);
    for (auto v : declared) {
      do {
        s.push_back(std::uint8_t((v & 0x7f) | (v >= 0x80 ? 0x80 : 0)));
        v >>= 7;
      } while (v);
    }
    for (const auto& p : parts) s.insert(s.end(), p.begin(), p.end());
    return framedStream(s);
  };
  const std::array<Bytes, 5> parts = {section[0], section[1], section[2], section[3], section[4]};
  const std::array<std::uint64_t, 4> declared = {sizes[0], sizes[1], sizes[2], sizes[3]};
  const std::uint8_t depth = raw[88];
  // The parts put back as they were: the same record (the forging itself is faithful).
  {
    const auto back = formats::unpackPolytopes(build(depth, parts, declared), "rebuilt.mmm", 0);
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0], rec);
  }
  expectRefused(build(13, parts, declared), "refinement depth 13 is above 12");
  {
    auto p = parts;
    auto d = declared;
    p[0].clear(), d[0] = 0;
    expectRefused(build(depth, p, d), "refinement flags end before the walk does");
    p = parts, d = declared;
    p[0].push_back(0), ++d[0];
    expectRefused(build(depth, p, d), "refinement flags:");
    p = parts, d = declared;
    p[3].push_back(0), ++d[2];
    expectRefused(build(depth, p, d), "left over in a section");
    d = declared;
    d[3] += 1000;
    expectRefused(build(depth, parts, d), "section sizes do not fit");
    d = declared;
    d[2] = 0, d[3] = 0;
    expectRefused(build(depth, parts, d), "section sizes do not fit");
  }
}

// ZPVX's four residual groups: a residual moved from one group to another, a byte too many in a
// group, or sizes that do not fit, are refused with the place named.
TEST(Packet, ForgedZpvxSectionsAreRefused) {
  const auto& sc = test::scenes().front();
  const auto rec = test::trajectory(sc, 3, 1, 0).front();
  const formats::VoxelFaces grid = *freespace::voxelFacesOf(sc.grid, test::testOptions().margin);
  const Bytes good = formats::packPolytopes({rec}, grid, formats::kPackedVoxelPolytopesChunk);
  const Bytes prefix(good.begin(), good.begin() + 40);
  const Bytes raw = inflatedStream(good, 40);
  // Head (88), depth, six sizes (flags, parents, four residual groups), flags, parents, bits, groups.
  std::size_t at = 89;
  std::uint64_t sizes[6];
  for (auto& x : sizes) x = lebAt(raw, at);
  const std::size_t rays = rec.range.size(), bits = (rays + 7) / 8;
  const std::size_t groups_at = at + sizes[0] + sizes[1] + bits;
  ASSERT_EQ(groups_at + sizes[2] + sizes[3] + sizes[4] + sizes[5], raw.size());
  ASSERT_GT(sizes[4], 0u);  // obstacle rays by the rules
  ASSERT_GT(sizes[5], 0u);  // and on faces
  auto rebuilt = [&](std::array<std::uint64_t, 6> declared, const Bytes& groups) {
    Bytes s(raw.begin(), raw.begin() + 89);
    for (auto v : declared) {
      do {
        s.push_back(std::uint8_t((v & 0x7f) | (v >= 0x80 ? 0x80 : 0)));
        v >>= 7;
      } while (v);
    }
    s.insert(s.end(), raw.begin() + std::ptrdiff_t(at), raw.begin() + std::ptrdiff_t(groups_at));
    s.insert(s.end(), groups.begin(), groups.end());
    return framedStream(s, prefix);
  };
  auto refused = [&](const Bytes& payload, const std::string& what) { expectRefused(payload, what, formats::kPackedVoxelPolytopesChunk); };
  const Bytes groups(raw.begin() + std::ptrdiff_t(groups_at), raw.end());
  const std::array<std::uint64_t, 6> declared = {sizes[0], sizes[1], sizes[2], sizes[3], sizes[4], sizes[5]};
  // Put back as they were: the same record.
  {
    const auto back = formats::unpackPolytopes(rebuilt(declared, groups), "rebuilt.mmm", 0, formats::kPackedVoxelPolytopesChunk);
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0], rec);
  }
  // The boundary between the obstacle groups moved by one byte: one group ends early, or the other
  // has a byte left over.
  {
    auto d = declared;
    --d[4], ++d[5];
    EXPECT_THROW(formats::unpackPolytopes(rebuilt(d, groups), "forged.mmm", 0, formats::kPackedVoxelPolytopesChunk), DataError);
  }
  {
    auto d = declared;
    Bytes g = groups;
    g.push_back(0), ++d[5];
    refused(rebuilt(d, g), "left over in a section");
    d = declared;
    d[5] += 1000;
    refused(rebuilt(d, groups), "section sizes do not fit");
    d = declared;
    d[2] = d[3] = d[4] = d[5] = 0;
    refused(rebuilt(d, groups), "section sizes do not fit");
  }
}

// ZPVC's coding byte and crossing symbols: bits above the four groups', and a symbol that steps past
// the crossings a ray has (or past the bound of 64), are refused with the place named; a group read
// the other way gives another record or a refusal, never this one.
TEST(Packet, ForgedZpvcCodingIsRefused) {
  const auto& sc = test::scenes().front();
  const auto rec = test::trajectory(sc, 3, 1, 0).front();
  const formats::VoxelFaces grid = *freespace::voxelFacesOf(sc.grid, test::testOptions().margin);
  const Bytes good = formats::packPolytopes({rec}, grid);
  const Bytes prefix(good.begin(), good.begin() + 40);
  const Bytes raw = inflatedStream(good, 40);
  // Head (88), depth, the coding byte, six sizes, flags, parents, bits, the four groups.
  const std::uint8_t modes = raw.at(89);
  ASSERT_NE(modes, 0) << "no group of this polytope is coded as crossings";
  std::size_t at = 90;
  std::uint64_t sizes[6];
  for (auto& x : sizes) x = lebAt(raw, at);
  const std::size_t bits = (rec.range.size() + 7) / 8;
  std::size_t group_at[4];
  group_at[0] = at + sizes[0] + sizes[1] + bits;
  for (int g = 1; g < 4; ++g) group_at[g] = group_at[g - 1] + sizes[1 + g];
  ASSERT_EQ(group_at[3] + sizes[5], raw.size());
  auto refused = [&](const Bytes& stream, const std::string& what) { expectRefused(framedStream(stream, prefix), what, formats::kPackedCrossingPolytopesChunk); };
  {
    const auto back = formats::unpackPolytopes(framedStream(raw, prefix), "rebuilt.mmm", 0, formats::kPackedCrossingPolytopesChunk);
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0], rec);
  }
  {
    Bytes b = raw;
    b[89] |= 0x10;
    refused(b, "bits set above the fourth");
  }
  const int g = std::countr_zero(unsigned(modes));  // a group of crossing symbols
  ASSERT_GT(sizes[2 + g], 0u);
  // Its first symbol replaced by one 65 crossings up (2 zigzag(65) = 260, two bytes), or by one far
  // beyond any ray's crossings but within the bound (2 zigzag(-64) = 254, two bytes).
  for (const std::uint32_t symbol : {260u, 254u}) {
    std::size_t len = 1;
    while (raw.at(group_at[g] + len - 1) & 0x80) ++len;
    Bytes b(raw.begin(), raw.begin() + std::ptrdiff_t(group_at[g]));
    b.push_back(std::uint8_t((symbol & 0x7f) | 0x80));
    b.push_back(std::uint8_t(symbol >> 7));
    b.insert(b.end(), raw.begin() + std::ptrdiff_t(group_at[g] + len), raw.end());
    // The group's declared size: one byte more or less; sizes below 128 keep their one byte.
    const std::uint64_t old_size = sizes[2 + g], new_size = old_size + 2 - len;
    ASSERT_TRUE(old_size < 128 && new_size < 128) << "the group's size would change its length: pick another scene";
    std::size_t size_at = 90;
    for (int k = 0; k < 2 + g; ++k)
      while (b.at(size_at++) & 0x80) {
      }
    b[size_at] = std::uint8_t(new_size);
    try {
      const auto back = formats::unpackPolytopes(framedStream(b, prefix), "forged.mmm", 0, formats::kPackedCrossingPolytopesChunk);
      ASSERT_EQ(back.size(), 1u);
      EXPECT_NE(back[0], rec) << symbol;  // a crossing that exists, far down: another record
      EXPECT_EQ(symbol, 254u) << "a step beyond 64 crossings was accepted";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("crossing"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("forged.mmm"), std::string::npos) << e.what();
    }
  }
  // The group read as residuals instead: not this record.
  {
    Bytes b = raw;
    b[89] = std::uint8_t(modes & ~(1u << g));
    try {
      const auto back = formats::unpackPolytopes(framedStream(b, prefix), "forged.mmm", 0, formats::kPackedCrossingPolytopesChunk);
      ASSERT_EQ(back.size(), 1u);
      EXPECT_NE(back[0], rec);
    } catch (const DataError&) {
    }
  }
}

TEST(Packet, VersionVectors) {
  using formats::VersionVector;
  const VersionVector a = {{0, 3}, {2, 5}}, b = {{1, 4}, {2, 7}};
  EXPECT_EQ(formats::maxVersions(a, b), (VersionVector{{0, 3}, {1, 4}, {2, 7}}));
  EXPECT_EQ(formats::maxVersions(a, {}), a);
  EXPECT_TRUE(formats::dominates(formats::maxVersions(a, b), a));
  EXPECT_FALSE(formats::dominates(a, b));
  EXPECT_TRUE(formats::dominates(a, {}));
  EXPECT_EQ(formats::nextSequence(a, 2), 5u);
  EXPECT_EQ(formats::nextSequence(a, 1), 0u);
}

}  // namespace
}  // namespace mmm
