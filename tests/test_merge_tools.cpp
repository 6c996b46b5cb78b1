// mmm-merge as robots and hosts run it: two robots' libraries made with the binaries; the merge in
// either order; a packet for a peer (by its library or by a version vector) applied, replayed and
// chained; bad, corrupted, truncated, foreign-version and out-of-order packets refused with their
// exit codes and the library left byte for byte as it was.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "core/crc32.hpp"
#include "support.hpp"

namespace mmm {
namespace {

using test::run;
using test::toolPath;

struct Fixture {
  test::TempDir dir;
  std::string a, b;  // robot 0's and robot 1's libraries, clustered, with viewpoints
  std::string world;  // the map their polytopes were cast in
};

const Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    const std::string world = x.world = x.dir / "w.bt";
    EXPECT_EQ(run(toolPath("mmm-world") + " --size 30x24x3 --obstacles 20 --seed 4 -o " + world).code, 0);
    std::ofstream(x.dir / "a.txt") << "15,12,1\n17,12,1\n19,13,1\n";
    std::ofstream(x.dir / "b.txt") << "13,10,1\n11,10,1\n15,8,1\n";
    for (const auto& [robot, lib] : {std::pair{0, &x.a}, {1, &x.b}}) {
      const std::string name = robot == 0 ? "a" : "b";
      *lib = x.dir / (name + ".mmm");
      const std::string polys = x.dir / (name + "-polytopes.mmm");
      EXPECT_EQ(run(toolPath("mmm-star") + " --map " + world + " --robot " + std::to_string(robot) + " --poses " +
                    (x.dir / (name + ".txt")) + " -o " + polys).code, 0);
      EXPECT_EQ(run(toolPath("mmm-frontier") + " --library " + *lib + " --robot " + std::to_string(robot) +
                    " --region 0,0,0,30,24,3 " + polys + " -o " + *lib).code, 0);
      EXPECT_EQ(run(toolPath("mmm-cluster") + " " + *lib + " -o " + *lib).code, 0);
      EXPECT_EQ(run(toolPath("mmm-viewpoint") + " " + *lib + " -o " + *lib).code, 0);
    }
    return x;
  }();
  return f;
}

nlohmann::json summary(const std::string& path) { return nlohmann::json::parse(test::slurp(path)); }

TEST(MmmMerge, MergesInEitherOrderAndPacketsMatchTheFullMerge) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string ab = d / "ab.mmm", ba = d / "ba.mmm";
  auto r = run(toolPath("mmm-merge") + " " + f.a + " " + f.b + " -o " + ab + " --json " + (d / "m.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << "nothing on stdout: " << r.out;
  const auto m = summary(d / "m.json");
  EXPECT_TRUE(m["changed"].get<bool>());
  EXPECT_EQ(m["counts"]["polytopes"].get<int>(), 6);
  EXPECT_EQ(m["counts"]["polytopes_added"].get<int>(), 3);
  EXPECT_GT(m["counts"]["clusters"].get<int>(), 0);
  EXPECT_GT(m["counts"]["viewpoints"].get<int>(), 0);
  ASSERT_EQ(run(toolPath("mmm-merge") + " --robot 0 " + f.b + " " + f.a + " -o " + ba).code, 0);
  EXPECT_EQ(test::slurpBytes(ab), test::slurpBytes(ba));
  // The host's merge reads back with mmm-info, owner robot 0, both robots in its version vector.
  r = run(toolPath("mmm-info") + " --json " + ab);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["owner"].get<int>(), 0);
  EXPECT_EQ(info["version_vector"].size(), 2u);
  // --versions prints it in the form --for takes.
  r = run(toolPath("mmm-info") + " --versions " + ab + " " + f.a);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "0:3,1:3\n0:3\n");
  EXPECT_EQ(run(toolPath("mmm-info") + " --versions " + (d / "m.json")).code, 65);

  // Robot 0's packet for robot 1, by robot 1's library: applied, robot 1 holds the full merge.
  const std::string packet = d / "p.mmm", b1 = d / "b1.mmm", full = d / "full.mmm";
  std::filesystem::copy_file(f.b, b1);
  r = run(toolPath("mmm-merge") + " --packet --for " + f.b + " " + f.a + " -o " + packet + " --json " + (d / "p.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto p = summary(d / "p.json");
  EXPECT_EQ(p["counts"]["polytopes"].get<int>(), 3);
  EXPECT_LT(p["counts"]["bytes"].get<int>() * 5, p["counts"]["library_bytes"].get<int>());
  r = run(toolPath("mmm-info") + " " + packet);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("packet from robot 0 for robot 1"), std::string::npos) << r.out;
  ASSERT_EQ(run(toolPath("mmm-merge") + " " + b1 + " " + packet + " -o " + b1).code, 0);
  ASSERT_EQ(run(toolPath("mmm-merge") + " " + f.b + " " + f.a + " -o " + full).code, 0);
  EXPECT_EQ(test::slurpBytes(b1), test::slurpBytes(full));
  // Replayed: exit 0, a warning, the library unchanged.
  r = run(toolPath("mmm-merge") + " " + b1 + " " + packet + " -o " + b1 + " --json " + (d / "r.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("replay"), std::string::npos) << r.err;
  EXPECT_EQ(summary(d / "r.json")["counts"]["packets_ignored"].get<int>(), 1);
  EXPECT_EQ(test::slurpBytes(b1), test::slurpBytes(full));

  // By a version vector, and from stdin: robot 1 already holds robot 0's first polytope.
  const std::string partial = d / "partial.mmm";
  ASSERT_EQ(run(toolPath("mmm-merge") + " --packet --for 0:1,1:3 " + f.a + " -o " + partial + " --json " + (d / "q.json")).code, 0);
  EXPECT_EQ(summary(d / "q.json")["counts"]["polytopes"].get<int>(), 2);
  ASSERT_EQ(run(toolPath("mmm-merge") + " --packet --for none " + f.a + " -o " + (d / "all.mmm") + " --json " + (d / "n.json")).code, 0);
  EXPECT_EQ(summary(d / "n.json")["counts"]["polytopes"].get<int>(), 3);
  // The partial packet does not apply to robot 1's library (it lacks robot 0's first polytope)...
  const Bytes before = test::slurpBytes(f.b);
  r = run(toolPath("mmm-merge") + " " + f.b + " " + partial + " -o " + (d / "gap.mmm"));
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("was made for a library holding robot 0's polytopes up to sequence 1"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d / "gap.mmm"));
  // ...but does after the full packet, given in either order, through stdin too.
  r = run("cat " + partial + " | " + toolPath("mmm-merge") + " " + f.b + " - " + (d / "all.mmm") + " -o " + (d / "chain.mmm"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(test::slurpBytes(d / "chain.mmm"), test::slurpBytes(full));
  EXPECT_EQ(test::slurpBytes(f.b), before);
}

TEST(MmmMerge, CorruptTruncatedAndForeignPacketsLeaveTheLibraryAsItWas) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string packet = d / "p.mmm", lib = d / "b.mmm";
  std::filesystem::copy_file(f.b, lib);
  const Bytes original = test::slurpBytes(lib);
  Bytes good;
  auto refused = [&](const Bytes& bad, const std::string& what) {
    const std::string file = d / "bad.mmm";
    test::spit(file, bad);
    const auto r = run(toolPath("mmm-merge") + " " + lib + " " + file + " -o " + lib);
    EXPECT_EQ(r.code, 65) << what << ": " << r.err;
    EXPECT_NE(r.err.find("bad.mmm"), std::string::npos) << r.err;
    EXPECT_EQ(test::slurpBytes(lib), original) << what;
  };
  // A packet as ZPLY, and one with the map's voxel grid (ZPVC).
  for (const std::string& map : {std::string(), " --map " + f.world}) {
    ASSERT_EQ(run(toolPath("mmm-merge") + " --packet --for " + f.b + map + " " + f.a + " -o " + packet).code, 0);
    good = test::slurpBytes(packet);
    for (std::size_t at : {std::size_t(9), std::size_t(30), std::size_t(100), good.size() / 2, good.size() - 20}) {
      Bytes bad = good;
      bad[at] ^= 0x10;
      refused(bad, "bit flipped at " + std::to_string(at) + map);
    }
    for (std::size_t n : {std::size_t(0), std::size_t(10), std::size_t(60), good.size() / 2, good.size() - 1})
      refused(Bytes(good.begin(), good.begin() + std::ptrdiff_t(n)), "cut at " + std::to_string(n) + map);
  }
  // A foreign major version with a valid header CRC: refused as such.
  Bytes foreign = good;
  foreign[8] = 2;
  const std::uint32_t crc = crc32(ByteSpan(foreign.data(), 16));
  std::memcpy(foreign.data() + 16, &crc, 4);
  refused(foreign, "major version 2");
  {
    test::spit(d / "bad.mmm", foreign);
    const auto r = run(toolPath("mmm-merge") + " " + lib + " " + (d / "bad.mmm") + " -o " + lib);
    EXPECT_NE(r.err.find("version"), std::string::npos) << r.err;
  }
  // Another exploration's library.
  const std::string other = d / "other.mmm";
  ASSERT_EQ(run(toolPath("mmm-frontier") + " --library " + other + " --region 0,0,0,10,10,3 -o " + other).code, 0);
  auto r = run(toolPath("mmm-merge") + " " + lib + " " + other + " -o " + lib);
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("exploration region"), std::string::npos) << r.err;
  EXPECT_EQ(test::slurpBytes(lib), original);
}

// The packet names the voxel grid of the map the polytopes were cast in (ZPVC), so that their ranges
// are predicted from voxel faces and sent as voxel-boundary crossings: fewer bytes, and the peer
// reaches the same full merge. The grid comes with the library (VGRD: mmm-star wrote its map's, and
// mmm-frontier, mmm-cluster and mmm-viewpoint kept it) or from --map; --minor 4 and 5 pack for older
// peers (ZPLY without the grid, 1.5's ZPVX).
TEST(MmmMerge, PacketsWithTheMapsVoxelGridAreSmallerAndApplyAlike) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string plain = d / "p.mmm", faced = d / "v.mmm", off = d / "off.mmm", own = d / "own.mmm", zpvx = d / "x.mmm";
  ASSERT_EQ(run(toolPath("mmm-merge") + " --packet --minor 4 --for " + f.b + " " + f.a + " -o " + plain).code, 0);
  auto r = run(toolPath("mmm-merge") + " --packet --for " + f.b + " --map " + f.world + " " + f.a + " -o " + faced + " --json " + (d / "v.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(run(toolPath("mmm-merge") + " --packet --for " + f.b + " " + f.a + " -o " + own).code, 0);
  ASSERT_EQ(run(toolPath("mmm-merge") + " --packet --minor 5 --for " + f.b + " " + f.a + " -o " + zpvx).code, 0);
  const std::size_t plain_bytes = test::slurpBytes(plain).size(), faced_bytes = test::slurpBytes(faced).size(),
                    zpvx_bytes = test::slurpBytes(zpvx).size();
  std::printf("robot 0's packet for robot 1: %zu bytes as ZPLY, %zu with the map's voxel grid as ZPVX, %zu as ZPVC\n", plain_bytes, zpvx_bytes,
              faced_bytes);
  EXPECT_LT(faced_bytes, plain_bytes);
  EXPECT_LT(zpvx_bytes, plain_bytes);
  EXPECT_LE(faced_bytes, zpvx_bytes);
  // Without --map, the library's own grid: the same packet, byte for byte.
  EXPECT_EQ(test::slurpBytes(own), test::slurpBytes(faced));
  // The libraries name the grid mmm-star's polytope files did (mmm-info: VGRD).
  for (const std::string& file : {f.a, f.b, f.dir / "a-polytopes.mmm"}) {
    auto j = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + file).out);
    if (j.contains("containers")) j = j["containers"][0];  // mmm-star's stream of polytope files
    ASSERT_TRUE(j["voxel_grid"].is_object()) << file;
    EXPECT_EQ(j["voxel_grid"], nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + faced).out)["voxel_grid"]) << file;
  }
  for (const auto& fc : {std::pair<std::string, std::string>{plain, "ZPLY"}, {zpvx, "ZPVX"}, {faced, "ZPVC"}}) {
    // (Plain copies: Clang 14 does not let a lambda capture a structured binding.)
    const std::string file = fc.first, chunk = fc.second;
    const auto j = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + file).out);
    EXPECT_TRUE(std::any_of(j["chunks"].begin(), j["chunks"].end(), [&](const auto& c) { return c["type"] == chunk; })) << file;
  }
  EXPECT_EQ(summary(d / "v.json")["counts"]["bytes"].get<std::size_t>(), faced_bytes);
  // mmm-info shows the grid: the world's voxel size, and mmm-star's default margin of two voxels.
  r = run(toolPath("mmm-info") + " --json " + faced);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto info = nlohmann::json::parse(r.out);
  ASSERT_TRUE(info["voxel_grid"].is_object()) << r.out;
  const double res = info["voxel_grid"]["resolution"].get<double>();
  EXPECT_GT(res, 0);
  EXPECT_DOUBLE_EQ(info["voxel_grid"]["margin"].get<double>(), 2 * res);
  EXPECT_TRUE(nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + plain).out)["voxel_grid"].is_null());
  // A margin that is not the one mmm-star used costs bytes, not content.
  ASSERT_EQ(run(toolPath("mmm-merge") + " --packet --for " + f.b + " --map " + f.world + " --margin 0 " + f.a + " -o " + off).code, 0);
  // Each applied to robot 1's library: the same library, byte for byte.
  std::vector<Bytes> applied;
  for (const std::string& packet : {plain, faced, off, zpvx}) {
    const std::string lib = d / "b.mmm";
    std::filesystem::copy_file(f.b, lib, std::filesystem::copy_options::overwrite_existing);
    r = run(toolPath("mmm-merge") + " " + lib + " " + packet + " -o " + lib);
    ASSERT_EQ(r.code, 0) << r.err;
    applied.push_back(test::slurpBytes(lib));
  }
  EXPECT_EQ(applied[0], applied[1]);
  EXPECT_EQ(applied[0], applied[2]);
  EXPECT_EQ(applied[0], applied[3]);
}

TEST(MmmMerge, UsageErrors) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string out = d / "o.mmm", packet = d / "p.mmm";
  ASSERT_EQ(run(toolPath("mmm-merge") + " --packet --for none " + f.a + " -o " + packet).code, 0);
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet " + f.a + " -o " + out).code, 64);                    // no --for
  EXPECT_EQ(run(toolPath("mmm-merge") + " --for none " + f.a + " -o " + out).code, 64);                  // --for alone
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for none " + f.a + " " + f.b + " -o " + out).code, 64);
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for 1:x " + f.a + " -o " + out).code, 64);
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for 2:1,1:1 " + f.a + " -o " + out).code, 64);     // not increasing
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for missing.mmm " + f.a + " -o " + out).code, 66);
  EXPECT_EQ(run(toolPath("mmm-merge") + " " + packet + " " + f.a + " -o " + out).code, 64);             // packet first
  EXPECT_EQ(run(toolPath("mmm-merge") + " " + f.a + " missing.mmm -o " + out).code, 66);
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for none " + packet + " -o " + out).code, 65);     // not a library
  EXPECT_EQ(run(toolPath("mmm-merge") + " --map " + f.world + " " + f.a + " " + f.b + " -o " + out).code, 64);   // --map without --packet
  EXPECT_EQ(run(toolPath("mmm-merge") + " --minor 4 " + f.a + " " + f.b + " -o " + out).code, 64);               // --minor without --packet
  for (const char* minor : {"3", "7", "x"})
    EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for none --minor " + minor + " " + f.a + " -o " + out).code, 64) << minor;
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for none --margin 0.1 " + f.a + " -o " + out).code, 64);   // --margin without --map
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for none --map " + f.world + " --margin nan " + f.a + " -o " + out).code, 64);
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for none --map missing.bt " + f.a + " -o " + out).code, 66);
  EXPECT_EQ(run(toolPath("mmm-merge") + " --packet --for none --map " + f.a + " " + f.a + " -o " + out).code, 65);  // not a map
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace mmm
