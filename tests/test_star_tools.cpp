// mmm-star and mmm-export as a user runs them: exit codes and messages, --poses with one map load,
// streams and libraries, determinism, and exports read back by assimp with mmm-info's counts.
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

#include "support.hpp"

namespace mmm {
namespace {

using test::run;
using test::toolPath;

// A small seeded world shared by the tests in this file.
const std::string& worldPath() {
  static test::TempDir dir;
  static std::string path = [] {
    const std::string p = dir / "w.bt";
    EXPECT_EQ(run(toolPath("mmm-world") + " --size 30x24x3 --obstacles 20 --seed 4 -o " + p).code, 0);
    return p;
  }();
  return path;
}

const std::string kPose = " --pose 15,12,1 ";

TEST(MmmStar, WritesAPolytopeMmmInfoReads) {
  test::TempDir d;
  const auto r = run(toolPath("mmm-star") + " --map " + worldPath() + kPose + "--robot 3 --sequence 7 --stamp 2.5 -o " +
                     (d / "p.mmm") + " --json " + (d / "s.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "");
  const auto info = run(toolPath("mmm-info") + " --json --full " + (d / "p.mmm"));
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["kind"], "polytope");
  EXPECT_EQ(j["polytopes"][0]["robot"], 3);
  EXPECT_EQ(j["polytopes"][0]["sequence"], 7);
  EXPECT_EQ(j["polytopes"][0]["stamp"], 2.5);
  EXPECT_EQ(j["polytopes"][0]["origin"], nlohmann::json::array({15.0, 12.0, 1.0}));
  const auto s = nlohmann::json::parse(test::slurp(d / "s.json"));
  EXPECT_EQ(s["counts"]["rays"], j["counts"]["rays"]);
  EXPECT_NEAR(s["counts"]["volume_m3"].get<double>(), j["polytopes"][0]["volume"].get<double>(), 1e-9);
}

TEST(MmmStar, SameInputSameBytes) {
  test::TempDir d;
  for (const char* f : {"a.mmm", "b.mmm"})
    ASSERT_EQ(run(toolPath("mmm-star") + " --map " + worldPath() + kPose + "-o " + (d / f)).code, 0);
  EXPECT_EQ(test::slurpBytes(d / "a.mmm"), test::slurpBytes(d / "b.mmm"));
}

TEST(MmmStar, ErrorsHaveTheirCodesAndNameTheMap) {
  test::TempDir d;
  const std::string base = toolPath("mmm-star") + " --map " + worldPath();
  auto r = run(base + " --pose 0.05,5,1 -o " + (d / "p.mmm"));  // in the outer wall
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find(worldPath()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("inside an obstacle"), std::string::npos) << r.err;
  r = run(base + " --pose 500,5,1 -o " + (d / "p.mmm"));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("outside the map"), std::string::npos) << r.err;
  EXPECT_EQ(run(base + " --pose nan,5,1 -o " + (d / "p.mmm")).code, 64);
  EXPECT_EQ(run(base + " --pose 15,12,inf -o " + (d / "p.mmm")).code, 64);
  EXPECT_EQ(run(base + kPose + "--range 0 -o " + (d / "p.mmm")).code, 64);
  EXPECT_EQ(run(base + kPose + "--range 1000 -o " + (d / "p.mmm")).code, 64);
  EXPECT_EQ(run(base + kPose + "--rays-h 1 -o " + (d / "p.mmm")).code, 64);
  EXPECT_EQ(run(base + kPose + "--rays-v 100000 -o " + (d / "p.mmm")).code, 64);
  EXPECT_EQ(run(base + kPose + "--band 2,2.5 -o " + (d / "p.mmm")).code, 64);  // robot outside its band
  EXPECT_EQ(run(base + " -o " + (d / "p.mmm")).code, 64);                         // no pose
  EXPECT_EQ(run(toolPath("mmm-star") + " --map /nonexistent.bt" + kPose + "-o " + (d / "p.mmm")).code, 66);
  EXPECT_EQ(run(toolPath("mmm-star") + " --map " + (d / "p.mmm") + kPose + "-o " + (d / "q.mmm")).code, 66);
  EXPECT_FALSE(test::fs::exists(d / "p.mmm"));  // no failed call left a file behind
  std::ofstream(d / "poses.txt") << "15,12,1\n# a comment\n\n15,12,nan\n";
  r = run(base + " --poses " + (d / "poses.txt") + " -o " + (d / "p.mmm"));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("poses.txt: line 4"), std::string::npos) << r.err;
}

TEST(MmmStar, ManyPosesAsAStreamOrALibraryWithOneMapLoad) {
  test::TempDir d;
  const int n = test::scaled(100, 20);
  {
    std::ofstream p(d / "poses.txt");
    for (int i = 0; i < n; ++i)  // inside the clear area around the start (15, 12)
      p << 15 + 2 * std::cos(0.0628 * i) << "," << 12 + 2 * std::sin(0.0628 * i) << ",1," << 0.01 * i << "\n";
  }
  auto r = run(toolPath("mmm-star") + " --map " + worldPath() + " --poses " + (d / "poses.txt") + " --robot 2 -o " +
               (d / "s.mmm") + " --json " + (d / "s.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + (d / "s.mmm")).out);
  EXPECT_EQ(j["kind"], "stream");
  EXPECT_EQ(j["counts"]["containers"], n);
  EXPECT_EQ(j["containers"][n - 1]["counts"]["polytopes"], 1);
  r = run(toolPath("mmm-star") + " --map " + worldPath() + " --poses " + (d / "poses.txt") +
          " --robot 2 --sequence 10 --layout library -o " + (d / "l.mmm"));
  ASSERT_EQ(r.code, 0) << r.err;
  j = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + (d / "l.mmm")).out);
  EXPECT_EQ(j["kind"], "library");
  EXPECT_EQ(j["counts"]["polytopes"], n);
  EXPECT_EQ(j["version_vector"][0]["next_sequence"], 10 + n);
  // Stdout and stdin: a pipe through mmm-info.
  r = run(toolPath("mmm-star") + " --map " + worldPath() + kPose + "-o - | " + toolPath("mmm-info") + " --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["kind"], "polytope");
}

std::pair<std::size_t, std::size_t> assimpCounts(const std::string& path) {
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile(path, 0);
  EXPECT_NE(s, nullptr) << importer.GetErrorString();
  std::size_t v = 0, f = 0;
  if (s)
    for (unsigned i = 0; i < s->mNumMeshes; ++i) {
      v += s->mMeshes[i]->mNumVertices;
      f += s->mMeshes[i]->mNumFaces;
    }
  return {v, f};
}

TEST(MmmExport, PlyObjGlbReadBackByAssimpWithMmmInfosCounts) {
  test::TempDir d;
  ASSERT_EQ(run(toolPath("mmm-star") + " --map " + worldPath() + kPose + "-o " + (d / "p.mmm")).code, 0);
  const auto j = nlohmann::json::parse(run(toolPath("mmm-info") + " --json " + (d / "p.mmm")).out);
  const std::size_t vertices = j["counts"]["vertices"], facets = j["counts"]["facets"];
  ASSERT_GT(facets, 100u);
  for (const char* ext : {"ply", "obj", "glb"}) {
    const std::string out = d / (std::string("p.") + ext);
    const auto r = run(toolPath("mmm-export") + " " + (d / "p.mmm") + " -o " + out);
    ASSERT_EQ(r.code, 0) << ext << ": " << r.err;
    const auto [v, f] = assimpCounts(out);
    EXPECT_EQ(f, facets) << ext;
    if (std::string(ext) == "ply") {
      EXPECT_EQ(v, vertices);  // OBJ and glTF split vertices per material
    }
  }
  EXPECT_TRUE(test::fs::exists(d / "p.mtl"));
  // The PLY's header names the properties scripts rely on (DESIGN.md section 3).
  const std::string ply = test::slurp(d / "p.ply");
  for (const char* prop : {"property float scalar_obstacle", "property float scalar_frontier", "property float scalar_robot",
                           "property float scalar_polytope", "property list uchar int vertex_indices",
                           "format binary_little_endian 1.0"})
    EXPECT_NE(ply.find(prop), std::string::npos) << prop;
  EXPECT_NE(ply.find("element vertex " + std::to_string(vertices) + "\n"), std::string::npos);
  EXPECT_NE(ply.find("element face " + std::to_string(facets) + "\n"), std::string::npos);
}

TEST(MmmExport, BadInputIs65AndUnknownFormatIs64) {
  test::TempDir d;
  test::spit(d / "bad.mmm", Bytes{0x89, 'M', 'M', 'M', 1, 2, 3});
  EXPECT_EQ(run(toolPath("mmm-export") + " " + (d / "bad.mmm") + " -o " + (d / "x.ply")).code, 65);
  EXPECT_FALSE(test::fs::exists(d / "x.ply"));
  EXPECT_EQ(run(toolPath("mmm-export") + " " + (d / "bad.mmm") + " -o " + (d / "x.stl")).code, 64);
}

}  // namespace
}  // namespace mmm
