// mmm-cluster and mmm-viewpoint as a user runs them: a round (mmm-frontier, mmm-cluster,
// mmm-viewpoint) in place; the same content whatever the polytope order; incremental updates
// through the tools; bad input refused with its exit code and the library left as it was; the
// export read back by a second PLY reader and by assimp, with viewpoint arrows in OBJ.
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <set>

#include "support.hpp"

namespace mmm {
namespace {

using test::run;
using test::toolPath;
namespace fs = std::filesystem;

struct Fixture {
  test::TempDir dir;
  std::string world, first, more, reversed;
};

// A small world; a stream of six polytopes, the same six in reverse order, and four more.
const Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    x.world = x.dir / "w.bt";
    EXPECT_EQ(run(toolPath("mmm-world") + " --size 30x24x3 --obstacles 20 --seed 4 -o " + x.world).code, 0);
    const std::vector<std::string> poses = {"15,12,1", "17,12,1", "19,13,1", "18,10,1", "13,10,1", "15,8,1"};
    std::ofstream(x.dir / "a.txt") << poses[0] + "\n" + poses[1] + "\n" + poses[2] + "\n" + poses[3] + "\n" + poses[4] + "\n" + poses[5] + "\n";
    std::ofstream(x.dir / "b.txt") << "21,15,1\n23,16,1\n10,12,1\n8,13,1\n";
    x.first = x.dir / "a.mmm";
    x.more = x.dir / "b.mmm";
    EXPECT_EQ(run(toolPath("mmm-star") + " --map " + x.world + " --robot 1 --poses " + (x.dir / "a.txt") + " -o " + x.first).code, 0);
    EXPECT_EQ(run(toolPath("mmm-star") + " --map " + x.world + " --robot 1 --sequence 6 --poses " + (x.dir / "b.txt") +
                  " -o " + x.more).code, 0);
    // The same six polytopes, one file each, listed in reverse.
    for (int i = 5; i >= 0; --i) {
      std::string name = "p";
      name += std::to_string(i);
      const std::string file = x.dir / (name + ".mmm");
      EXPECT_EQ(run(toolPath("mmm-star") + " --map " + x.world + " --robot 1 --pose " + poses[std::size_t(i)] +
                    " --sequence " + std::to_string(i) + " -o " + file).code, 0);
      x.reversed += " " + file;
    }
    return x;
  }();
  return f;
}

nlohmann::json summary(const std::string& path) { return nlohmann::json::parse(test::slurp(path)); }

nlohmann::json info(const std::string& file) {
  const auto r = run(toolPath("mmm-info") + " --json " + file);
  EXPECT_EQ(r.code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

// frontier -> cluster -> viewpoint, in place on `lib`.
void round(const std::string& lib, const std::string& inputs, const test::TempDir& d) {
  auto r = run(toolPath("mmm-frontier") + " --library " + lib + " --region 0,0,0,30,24,3 " + inputs + " -o " + lib);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run(toolPath("mmm-cluster") + " " + lib + " -o " + lib + " --json " + (d / "c.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run(toolPath("mmm-viewpoint") + " " + lib + " -o " + lib + " --json " + (d / "v.json"));
  ASSERT_EQ(r.code, 0) << r.err;
}

TEST(MmmCluster, ARoundInPlaceAndTheSameBytesInAnyOrder) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string a = d / "a.mmm", b = d / "b.mmm";
  round(a, f.first, d);
  const auto c = summary(d / "c.json"), v = summary(d / "v.json");
  EXPECT_TRUE(c["full"].get<bool>());
  EXPECT_GT(c["counts"]["clusters"].get<int>(), 5);
  EXPECT_EQ(c["counts"]["reclustered"], c["counts"]["frontiers"]);
  EXPECT_EQ(v["counts"]["viewpoints"].get<int>() + v["counts"]["clusters_without_viewpoint"].get<int>(),
            v["counts"]["clusters"].get<int>());
  EXPECT_GT(v["counts"]["super_viewpoints"].get<int>(), 0);
  EXPECT_LE(v["counts"]["super_viewpoints"].get<int>(), v["counts"]["viewpoints"].get<int>());
  // mmm-info reads the SFI chunks.
  const auto j = info(a);
  EXPECT_EQ(j["counts"]["clusters"], c["counts"]["clusters"]);
  EXPECT_EQ(j["counts"]["viewpoints"], v["counts"]["viewpoints"]);
  EXPECT_EQ(j["counts"]["super_viewpoints"], v["counts"]["super_viewpoints"]);
  EXPECT_EQ(j["counts"]["unclustered"], 0);
  // The same polytopes in reverse order, one file each: the same bytes.
  round(b, f.reversed, d);
  EXPECT_EQ(test::slurpBytes(a), test::slurpBytes(b));
  // Nothing changed: running the stages again changes nothing.
  const Bytes before = test::slurpBytes(a);
  ASSERT_EQ(run(toolPath("mmm-cluster") + " " + a + " -o " + a + " --json " + (d / "c2.json")).code, 0);
  ASSERT_EQ(run(toolPath("mmm-viewpoint") + " " + a + " -o " + a).code, 0);
  EXPECT_EQ(test::slurpBytes(a), before);
  EXPECT_EQ(summary(d / "c2.json")["counts"]["reclustered"], 0);
}

TEST(MmmCluster, NewPolytopesReclusterOnlyWhatChanged) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string lib = d / "l.mmm";
  round(lib, f.first, d);
  const int clusters = summary(d / "c.json")["counts"]["clusters"];
  auto r = run(toolPath("mmm-frontier") + " --library " + lib + " " + f.more + " -o " + lib + " --json " + (d / "f.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto fj = summary(d / "f.json");
  EXPECT_GT(fj["counts"]["clusters_dissolved"].get<int>(), 0);
  EXPECT_GT(fj["counts"]["unclustered"].get<int>(), 0);
  EXPECT_EQ(fj["counts"]["clusters"].get<int>(), clusters - fj["counts"]["clusters_dissolved"].get<int>());
  // mmm-info: the library is valid and knows what is unclustered.
  EXPECT_EQ(info(lib)["counts"]["unclustered"], fj["counts"]["unclustered"]);
  r = run(toolPath("mmm-cluster") + " " + lib + " -o " + lib + " --json " + (d / "c.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto c = summary(d / "c.json");
  EXPECT_FALSE(c["full"].get<bool>());
  EXPECT_LT(c["counts"]["reclustered"].get<int>(), c["counts"]["frontiers"].get<int>());
  EXPECT_GT(c["counts"]["clusters_kept"].get<int>(), 0);
  // Other parameters: everything anew, with a warning.
  r = run(toolPath("mmm-cluster") + " " + lib + " --k 8 -o " + lib + " --json " + (d / "c.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(summary(d / "c.json")["full"].get<bool>());
  EXPECT_NE(r.err.find("other parameters"), std::string::npos) << r.err;
  ASSERT_EQ(run(toolPath("mmm-viewpoint") + " " + lib + " --map " + f.world + " -o " + lib).code, 0);
}

TEST(MmmCluster, BadInputIsRefusedAndNothingIsLost) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string lib = d / "l.mmm", out = d / "out.mmm";
  ASSERT_EQ(run(toolPath("mmm-frontier") + " --library " + lib + " " + f.first + " -o " + lib).code, 0);
  // Viewpoints before clusters: a data error, nothing written.
  auto r = run(toolPath("mmm-viewpoint") + " " + lib + " -o " + out);
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("run mmm-cluster first"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  ASSERT_EQ(run(toolPath("mmm-cluster") + " " + lib + " -o " + lib).code, 0);
  const Bytes good = test::slurpBytes(lib);
  // Options out of bounds: usage errors.
  for (const std::string bad : {"--k 0", "--k 101", "--sigma 0", "--sigma nan", "--w-normal -1", "--max-extent 0",
                                "--max-normal-spread 181", "--eigensolver lapack", "--w-tangential inf"}) {
    r = run(toolPath("mmm-cluster") + " " + lib + " " + bad + " -o " + lib);
    EXPECT_EQ(r.code, 64) << bad << ": " << r.err;
  }
  for (const std::string bad : {"--r-min 3 --r-max 2", "--clearance -1", "--svp-radius nan", "--w-theta -2", "--r-opt 2000"}) {
    r = run(toolPath("mmm-viewpoint") + " " + lib + " " + bad + " -o " + lib);
    EXPECT_EQ(r.code, 64) << bad << ": " << r.err;
  }
  r = run(toolPath("mmm-viewpoint") + " " + lib + " --map " + (d / "missing.bt") + " -o " + lib);
  EXPECT_EQ(r.code, 66) << r.err;
  EXPECT_EQ(test::slurpBytes(lib), good);
  // Damaged libraries: truncated, a flipped bit in each SFI chunk, empty: exit 65, nothing written.
  std::vector<Bytes> damaged = {Bytes(good.begin(), good.begin() + std::ptrdiff_t(good.size() / 2)), Bytes{}};
  for (const std::size_t at : {good.size() - 20, good.size() - 200, good.size() - 2000}) {
    Bytes b = good;
    b[at] ^= 0x10;
    damaged.push_back(b);
  }
  for (std::size_t i = 0; i < damaged.size(); ++i) {
    test::spit(d / "bad.mmm", damaged[i]);
    for (const std::string tool : {"mmm-cluster", "mmm-viewpoint", "mmm-export"}) {
      r = run(toolPath(tool) + " " + (d / "bad.mmm") + " -o " + (tool == "mmm-export" ? d / "x.ply" : out));
      EXPECT_EQ(r.code, 65) << tool << " on damage " << i << ": " << r.err;
      EXPECT_NE(r.err.find("bad.mmm"), std::string::npos) << r.err;
    }
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(d / "x.ply"));
  }
  // mmm-frontier over a damaged clustered library leaves it as it was.
  test::spit(d / "bad.mmm", damaged[2]);
  r = run(toolPath("mmm-frontier") + " --library " + (d / "bad.mmm") + " " + f.more + " -o " + (d / "bad.mmm"));
  EXPECT_EQ(r.code, 65);
  EXPECT_EQ(test::slurpBytes(d / "bad.mmm"), damaged[2]);
}

TEST(MmmExport, ClustersAndViewpointsReadBackByTwoReaders) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string lib = d / "l.mmm";
  round(lib, f.first, d);
  const auto c = summary(d / "c.json"), v = summary(d / "v.json");
  auto r = run(toolPath("mmm-export") + " " + lib + " -o " + (d / "l.ply"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto ply = test::readPlyData(d / "l.ply");
  ASSERT_TRUE(ply.complete);
  EXPECT_EQ(ply.order, (std::vector<std::string>{"vertex", "face", "viewpoint", "super_viewpoint"}));
  const auto& faces = ply.elements.at("face").values;
  std::set<double> ids;
  std::size_t clustered = 0;
  for (std::size_t i = 0; i < faces.at("scalar_cluster").size(); ++i) {
    const double id = faces.at("scalar_cluster")[i];
    if (id >= 0) {
      ids.insert(id);
      ++clustered;
      EXPECT_EQ(faces.at("scalar_frontier")[i], 1.0);
    }
  }
  EXPECT_EQ(ids.size(), c["counts"]["clusters"].get<std::size_t>());
  EXPECT_EQ(clustered, c["counts"]["frontiers"].get<std::size_t>());
  const auto& vp = ply.elements.at("viewpoint");
  EXPECT_EQ(vp.count, v["counts"]["viewpoints"].get<std::size_t>());
  EXPECT_EQ(ply.elements.at("super_viewpoint").count, v["counts"]["super_viewpoints"].get<std::size_t>());
  for (std::size_t i = 0; i < vp.count; ++i) {
    EXPECT_TRUE(ids.count(vp.values.at("cluster")[i]));
    const double n = std::hypot(vp.values.at("nx")[i], vp.values.at("ny")[i], vp.values.at("nz")[i]);
    EXPECT_NEAR(n, 1.0, 1e-5);
  }
  // assimp reads the mesh (and skips our extra elements).
  Assimp::Importer imp;
  const aiScene* s = imp.ReadFile(d / "l.ply", 0);
  ASSERT_NE(s, nullptr) << imp.GetErrorString();
  std::size_t n = 0;
  for (unsigned i = 0; i < s->mNumMeshes; ++i) n += s->mMeshes[i]->mNumFaces;
  EXPECT_EQ(n, ply.elements.at("face").count);
  // OBJ and glTF: every viewpoint and super viewpoint an arrow of 6 triangles.
  const std::size_t markers = vp.count + ply.elements.at("super_viewpoint").count;
  for (const std::string ext : {"obj", "glb"}) {
    ASSERT_EQ(run(toolPath("mmm-export") + " " + lib + " -o " + (d / ("l." + ext))).code, 0);
    Assimp::Importer im;
    const aiScene* sc = im.ReadFile(d / ("l." + ext), 0);
    ASSERT_NE(sc, nullptr) << im.GetErrorString();
    std::size_t m = 0;
    for (unsigned i = 0; i < sc->mNumMeshes; ++i) m += sc->mMeshes[i]->mNumFaces;
    EXPECT_EQ(m, ply.elements.at("face").count + 6 * markers) << ext;
  }
}

}  // namespace
}  // namespace mmm
