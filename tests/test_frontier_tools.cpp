// mmm-frontier as a user runs it: one call a polytope, all in one call, any order or a stream on
// stdin give the same library bytes; duplicates are ignored and reported; bad input leaves the
// library on disk exactly as it was; mmm-export of a library is read back by assimp and by a
// second PLY reader (below) with mmm-info's counts.
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>

#include "core/crc32.hpp"
#include "support.hpp"

namespace mmm {
namespace {

using test::run;
using test::toolPath;
namespace fs = std::filesystem;

struct Fixture {
  test::TempDir dir;
  std::string world, stream;
  std::vector<std::string> single;  // p0.mmm ... : the same polytopes, one file each
};

const std::vector<std::string> kPoses = {"15,12,1", "17,12,1", "19,13,1", "18,10,1", "13,10,1", "15,8,1"};

// A small world, six polytopes as one stream and as six files.
const Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    x.world = x.dir / "w.bt";
    EXPECT_EQ(run(toolPath("mmm-world") + " --size 30x24x3 --obstacles 20 --seed 4 -o " + x.world).code, 0);
    std::ofstream(x.dir / "poses.txt") << [] {
      std::string s;
      for (const auto& p : kPoses) s += p + "\n";
      return s;
    }();
    x.stream = x.dir / "s.mmm";
    EXPECT_EQ(run(toolPath("mmm-star") + " --map " + x.world + " --robot 2 --poses " + (x.dir / "poses.txt") + " -o " + x.stream).code, 0);
    for (std::size_t i = 0; i < kPoses.size(); ++i) {
      std::string name = "p";  // (GCC 12 warns, wrongly, about "p" + std::to_string(i) here)
      name += std::to_string(i);
      x.single.push_back(x.dir / (name + ".mmm"));
      EXPECT_EQ(run(toolPath("mmm-star") + " --map " + x.world + " --robot 2 --pose " + kPoses[i] + " --sequence " +
                    std::to_string(i) + " -o " + x.single.back())
                    .code,
                0);
    }
    return x;
  }();
  return f;
}

std::string frontierCmd(const std::string& lib, const std::string& inputs, const std::string& extra = "") {
  return toolPath("mmm-frontier") + " --library " + lib + " " + extra + " " + inputs + " -o " + lib;
}

nlohmann::json info(const std::string& file) {
  const auto r = run(toolPath("mmm-info") + " --json --full " + file);
  EXPECT_EQ(r.code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

TEST(MmmFrontier, OneCallEachAllInOneAnyOrderOrAStreamGiveTheSameBytes) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string a = d / "a.mmm", b = d / "b.mmm", c = d / "c.mmm", s = d / "s.mmm";
  for (const auto& p : f.single) ASSERT_EQ(run(frontierCmd(a, p)).code, 0);
  std::string all, reversed;
  for (std::size_t i = 0; i < f.single.size(); ++i) {
    all += f.single[i] + " ";
    reversed += f.single[f.single.size() - 1 - i] + " ";
  }
  const auto r = run(frontierCmd(b, all, "--json " + (d / "b.json")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "");
  ASSERT_EQ(run(frontierCmd(c, reversed)).code, 0);
  ASSERT_EQ(run("cat " + f.stream + " | " + frontierCmd(s, "-")).code, 0);
  const Bytes want = test::slurpBytes(a);
  EXPECT_EQ(test::slurpBytes(b), want);
  EXPECT_EQ(test::slurpBytes(c), want);
  EXPECT_EQ(test::slurpBytes(s), want);

  const auto j = info(a);
  EXPECT_EQ(j["kind"], "library");
  EXPECT_EQ(j["counts"]["polytopes"], 6);
  EXPECT_EQ(j["version_vector"], nlohmann::json::parse(R"([{"robot":2,"next_sequence":6}])"));
  const auto sum = nlohmann::json::parse(test::slurp(d / "b.json"));
  EXPECT_EQ(sum["counts"]["frontiers"], j["counts"]["frontiers"]);
  EXPECT_EQ(sum["counts"]["polytopes_added"], 6);
  EXPECT_GT(j["counts"]["frontiers"].get<int>(), 0);
  EXPECT_EQ(sum["counts"]["frontiers_added"].get<int>() - sum["counts"]["frontiers_deleted"].get<int>(),
            j["counts"]["frontiers"].get<int>());
  EXPECT_GT(sum["counts"]["frontiers_deleted"].get<int>(), 0);
}

TEST(MmmFrontier, ADuplicatePolytopeIsIgnoredAndReported) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string lib = d / "l.mmm";
  ASSERT_EQ(run(frontierCmd(lib, f.stream)).code, 0);
  const Bytes before = test::slurpBytes(lib);
  const auto r = run(frontierCmd(lib, f.single[3], "--json " + (d / "j.json")));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("mmm-frontier: warning: " + f.single[3] + ": polytope (robot 2, sequence 3) is already in the library"),
            std::string::npos)
      << r.err;
  const auto j = nlohmann::json::parse(test::slurp(d / "j.json"));
  EXPECT_EQ(j["counts"]["duplicates"], 1);
  EXPECT_EQ(j["warnings"].size(), 1u);
  EXPECT_EQ(test::slurpBytes(lib), before);
}

TEST(MmmFrontier, ANewLibraryKeepsItsRegionAndOwner) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string lib = d / "l.mmm";
  ASSERT_EQ(run(frontierCmd(lib, f.stream, "--robot 5 --region 10,5,0,20,15,3")).code, 0);
  const auto j = info(lib);
  EXPECT_EQ(j["owner"], 5);
  EXPECT_EQ(j["region"]["min"], nlohmann::json::parse("[10.0,5.0,0.0]"));
  ASSERT_GT(j["frontiers"].size(), 0u);
  for (const auto& fr : j["frontiers"]) {
    const auto c = fr["centre"];
    EXPECT_TRUE(c[0] >= 10 && c[0] <= 20 && c[1] >= 5 && c[1] <= 15 && c[2] >= 0 && c[2] <= 3) << c;
  }
  // An unbounded library of the same polytopes has more frontiers.
  ASSERT_EQ(run(frontierCmd(d / "u.mmm", f.stream)).code, 0);
  EXPECT_GT(info(d / "u.mmm")["counts"]["frontiers"].get<int>(), j["counts"]["frontiers"].get<int>());
  // The same options again are fine; others are refused (64), the library untouched.
  const Bytes before = test::slurpBytes(lib);
  EXPECT_EQ(run(frontierCmd(lib, "", "--robot 5 --region 10,5,0,20,15,3")).code, 0);
  auto r = run(frontierCmd(lib, f.single[0], "--robot 6"));
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("belongs to robot 5"), std::string::npos) << r.err;
  r = run(frontierCmd(lib, f.single[0], "--region 0,0,0,1,1,1"));
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("region"), std::string::npos) << r.err;
  EXPECT_EQ(run(frontierCmd(d / "x.mmm", "", "--region 1,2,3")).code, 64);
  EXPECT_EQ(run(frontierCmd(d / "x.mmm", "", "--region 5,0,0,1,1,nan")).code, 64);
  EXPECT_EQ(run(frontierCmd(d / "x.mmm", "", "--region 5,0,0,1,1,1")).code, 64);  // max below min
  EXPECT_EQ(test::slurpBytes(lib), before);
  EXPECT_FALSE(fs::exists(d / "x.mmm"));
}

// Every file in `dir` with its bytes: a failed call must change none and add none.
std::map<std::string, Bytes> snapshot(const fs::path& dir) {
  std::map<std::string, Bytes> out;
  for (const auto& e : fs::directory_iterator(dir)) out[e.path().filename().string()] = test::slurpBytes(e.path());
  return out;
}

// The environment of process `pid` as one string, entries separated by newlines.
std::string environmentOf(pid_t pid) {
  std::string e = test::slurp("/proc/" + std::to_string(pid) + "/environ");
  std::replace(e.begin(), e.end(), '\0', '\n');
  return "\n" + e;
}

// core/huge_page_malloc.hpp: mmm-frontier runs itself again with glibc's huge-page malloc before it
// reads anything, so a polytope stream on its stdin arrives whole, and the library is the same bytes
// as with the re-run turned off.
TEST(MmmFrontier, RunsItselfAgainWithHugePageMallocAndReadsItsStdinWhole) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "sanitized build: the sanitizer's allocator replaces malloc, and the tool does not run itself again";
#endif
  const std::string thp = test::slurp("/sys/kernel/mm/transparent_hugepage/enabled");
  if (thp.empty() || thp.find("[never]") != std::string::npos)
    GTEST_SKIP() << "the kernel's transparent huge pages are off (" << thp << "): the tool does not run itself again";
  const auto& f = fixture();
  test::TempDir d;
  const std::string plain = d / "plain.mmm", huge = d / "huge.mmm";
  ASSERT_EQ(run("MMM_HUGE_PAGE_MALLOC=0 " + frontierCmd(plain, "- < " + f.stream)).code, 0);

  int in[2];
  ASSERT_EQ(pipe(in), 0);
  unsetenv("MMM_HUGE_PAGE_MALLOC");  // (as a user's shell would have it)
  unsetenv("GLIBC_TUNABLES");
  const pid_t pid = test::spawn({toolPath("mmm-frontier"), "--library", huge, "-", "-o", huge}, in[0], in[1]);
  close(in[0]);
  // It blocks reading stdin: once run again, its environment names the tunable.
  bool again = false;
  for (int i = 0; i < 1000 && !again; ++i) {
    const std::string e = environmentOf(pid);
    again = e.find("\nGLIBC_TUNABLES=glibc.malloc.hugetlb=1\n") != std::string::npos &&
            e.find("\nMMM_HUGE_PAGE_MALLOC=1\n") != std::string::npos;
    if (!again) usleep(10000);
  }
  EXPECT_TRUE(again) << "mmm-frontier did not run itself again with glibc.malloc.hugetlb=1 within 10 s";
  const Bytes stream = test::slurpBytes(f.stream);
  std::size_t sent = 0;
  while (sent < stream.size()) {
    const ssize_t n = write(in[1], stream.data() + sent, stream.size() - sent);
    ASSERT_GT(n, 0);
    sent += std::size_t(n);
  }
  close(in[1]);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(test::slurpBytes(huge), test::slurpBytes(plain));
}

TEST(MmmFrontier, BadInputLeavesTheLibraryExactlyAsItWas) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string lib = d / "l.mmm";
  ASSERT_EQ(run(frontierCmd(lib, f.single[0] + " " + f.single[1])).code, 0);
  const Bytes good = test::slurpBytes(f.single[2]);

  // A polytope of format major version 2 (its header CRC made right, so only the version is wrong).
  Bytes v2 = good;
  v2[8] = 2;
  const std::uint32_t crc = crc32(ByteSpan(v2.data(), 16));
  std::memcpy(v2.data() + 16, &crc, 4);
  test::spit(d / "v2.mmm", v2);
  Bytes truncated(good.begin(), good.begin() + std::ptrdiff_t(good.size() / 2));
  test::spit(d / "cut.mmm", truncated);
  Bytes flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  test::spit(d / "flip.mmm", flipped);
  test::spit(d / "empty.mmm", Bytes{});
  const auto before = snapshot(d.path);

  struct Case {
    std::string inputs, message;
    int code;
  };
  const std::vector<Case> cases = {
      {d / "v2.mmm", "format version 2", 65},
      {d / "cut.mmm", "cut.mmm", 65},
      {d / "flip.mmm", "CRC", 65},
      {d / "empty.mmm", "empty.mmm", 65},
      {f.single[2] + " " + (d / "cut.mmm"), "cut.mmm", 65},  // a good one first: still nothing written
      {d / "missing.mmm", "missing.mmm", 66},
      {f.world, "w.bt", 65},  // not an mmm file at all
  };
  for (const auto& c : cases) {
    const auto r = run(frontierCmd(lib, c.inputs));
    EXPECT_EQ(r.code, c.code) << c.inputs << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.inputs << ": " << r.err;
    EXPECT_EQ(r.err.rfind("mmm-frontier: error: ", 0), 0u) << r.err;
    EXPECT_EQ(snapshot(d.path), before) << c.inputs;
  }

  // A corrupted library: refused, left as it is.
  Bytes lib_bytes = test::slurpBytes(lib);
  lib_bytes[lib_bytes.size() / 3] ^= 0x01;
  test::spit(lib, lib_bytes);
  const auto corrupted = snapshot(d.path);
  auto r = run(frontierCmd(lib, f.single[2]));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find(lib), std::string::npos) << r.err;
  EXPECT_EQ(snapshot(d.path), corrupted);
  // An empty library file is not an empty library: refused.
  test::spit(lib, Bytes{});
  EXPECT_EQ(run(frontierCmd(lib, f.single[2])).code, 65);
  EXPECT_EQ(test::slurpBytes(lib), Bytes{});
}

// Our PLY read back by the tests' own reader (support.hpp): counts and face properties.
struct PlyFaces {
  std::size_t vertices = 0, faces = 0;
  std::map<std::string, std::vector<float>> face_props;
};
PlyFaces readPly(const std::string& path) {
  const auto d = test::readPlyData(path);
  EXPECT_TRUE(d.complete) << "trailing or missing bytes in " << path;
  PlyFaces out;
  if (!d.elements.count("vertex") || !d.elements.count("face")) return out;
  out.vertices = d.elements.at("vertex").count;
  out.faces = d.elements.at("face").count;
  for (const auto& [name, v] : d.elements.at("face").values)
    if (name.rfind("scalar_", 0) == 0) out.face_props[name].assign(v.begin(), v.end());
  return out;
}

TEST(MmmExport, ALibraryAsPlyWithItsLiveFrontiersReadBackTwice) {
  const auto& f = fixture();
  test::TempDir d;
  const std::string lib = d / "l.mmm";
  ASSERT_EQ(run(frontierCmd(lib, f.stream)).code, 0);
  ASSERT_EQ(run(frontierCmd(d / "o.mmm", f.single[0], "--robot 7")).code, 0);
  const auto j = info(lib);
  const auto r = run(toolPath("mmm-export") + " " + lib + " -o " + (d / "l.ply") + " --json " + (d / "e.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto ply = readPly(d / "l.ply");
  EXPECT_EQ(ply.faces, j["counts"]["facets"].get<std::size_t>());
  EXPECT_EQ(ply.vertices, j["counts"]["vertices"].get<std::size_t>());
  const auto& fr = ply.face_props.at("scalar_frontier");
  EXPECT_EQ(std::size_t(std::count(fr.begin(), fr.end(), 1.f)), j["counts"]["frontiers"].get<std::size_t>());
  const auto& poly = ply.face_props.at("scalar_polytope");
  EXPECT_EQ(*std::max_element(poly.begin(), poly.end()), 5.f);
  for (float robot : ply.face_props.at("scalar_robot")) EXPECT_EQ(robot, 2.f);
  ASSERT_EQ(ply.face_props.count("scalar_obstacle"), 1u);
  // assimp reads the same mesh.
  Assimp::Importer imp;
  const aiScene* s = imp.ReadFile(d / "l.ply", 0);
  ASSERT_NE(s, nullptr) << imp.GetErrorString();
  std::size_t faces = 0;
  for (unsigned i = 0; i < s->mNumMeshes; ++i) faces += s->mMeshes[i]->mNumFaces;
  EXPECT_EQ(faces, ply.faces);
  // A library mmm-star wrote (no frontiers computed yet) exports with them computed.
  ASSERT_EQ(run(toolPath("mmm-star") + " --map " + f.world + " --robot 2 --layout library --poses " + (f.dir / "poses.txt") +
                " -o " + (d / "star.mmm"))
                .code,
            0);
  EXPECT_TRUE(info(d / "star.mmm")["counts"]["frontiers"].is_null());
  ASSERT_EQ(run(toolPath("mmm-export") + " " + (d / "star.mmm") + " -o " + (d / "star.ply")).code, 0);
  const auto star_ply = readPly(d / "star.ply");
  const auto& fr2 = star_ply.face_props.at("scalar_frontier");
  EXPECT_EQ(std::size_t(std::count(fr2.begin(), fr2.end(), 1.f)), j["counts"]["frontiers"].get<std::size_t>());
}

}  // namespace
}  // namespace mmm
