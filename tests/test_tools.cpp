// The built tools as a user runs them: --help/--version, exit codes, stdin, JSON, the shared data.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include <random>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>

#include "core/bytes.hpp"
#include "core/error.hpp"
#include "formats/container.hpp"
#include "formats/packet.hpp"
#include "formats/records.hpp"
#include "plan/mission.hpp"
#include "info/describe.hpp"
#include "samples.hpp"
#include "support.hpp"

namespace mmm {
namespace {

using test::run;
using test::toolPath;

// Every tool built (each mmm-* binary in the tools folder): a new tool is covered without a list to keep.
const std::vector<std::string> kTools = [] {
  std::vector<std::string> out;
  for (const auto& e : test::fs::directory_iterator(MMM_TOOLS_DIR)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("mmm-", 0) == 0 && e.is_regular_file() && (e.status().permissions() & test::fs::perms::owner_exec) != test::fs::perms::none)
      out.push_back(name);
  }
  std::sort(out.begin(), out.end());
  return out;
}();

TEST(Tools, AllToolsAreBuilt) {
  for (const std::string t : {"mmm-info", "mmm-world", "mmm-star", "mmm-frontier", "mmm-cluster", "mmm-viewpoint", "mmm-export"})
    EXPECT_NE(std::find(kTools.begin(), kTools.end(), t), kTools.end()) << t;
}
const test::fs::path kSamples = test::fs::path(MMM_SOURCE_DIR) / "formats" / "samples";

TEST(Tools, HelpAndVersionGoToStdoutWithExitZero) {
  for (const auto& t : kTools) {
    auto r = run(toolPath(t) + " --help");
    EXPECT_EQ(r.code, 0) << t;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << t;
    EXPECT_NE(r.out.find("--version"), std::string::npos) << t;
    EXPECT_EQ(r.err, "") << t;
    r = run(toolPath(t) + " --version");
    EXPECT_EQ(r.code, 0) << t;
    EXPECT_EQ(r.out, t + " " + MMM_VERSION + "\n");
    EXPECT_EQ(r.err, "");
  }
}

// The man page the build writes (man/man1/TOOL.1, from --help-man) is well-formed roff (groff warns
// about nothing) and documents every long option --help lists, for every tool and subcommand.
TEST(Tools, ManPagesAreWellFormedAndDocumentEveryOption) {
  const test::fs::path man = test::fs::path(MMM_TOOLS_DIR).parent_path() / "man" / "man1";
  for (const auto& t : kTools) {
    const std::string page = (man / (t + ".1")).string();
    ASSERT_TRUE(test::fs::exists(page)) << page;
    const std::string text = test::slurp(page);
    EXPECT_EQ(text, run(toolPath(t) + " --help-man").out) << t;
    const auto g = run("groff -man -Tutf8 -ww -z " + page);
    EXPECT_EQ(g.code, 0) << t;
    EXPECT_EQ(g.err, "") << t << ": groff: " << g.err;
    std::string help = run(toolPath(t) + " --help").out;
    if (t == "mmm-plan")
      for (const std::string sub : {"meeting", "lonely", "matrix"}) help += run(toolPath(t) + " " + sub + " --help").out;
    std::size_t options = 0;
    for (std::size_t at = help.find("--"); at != std::string::npos; at = help.find("--", at + 2)) {
      std::size_t end = at + 2;
      while (end < help.size() && (std::isalnum(static_cast<unsigned char>(help[end])) || help[end] == '-')) ++end;
      if (end == at + 2 || (at > 0 && help[at - 1] != ' ' && help[at - 1] != ',')) continue;
      std::string roff;
      for (std::size_t k = at; k < end; ++k) roff += help[k] == '-' ? std::string("\\-") : std::string(1, help[k]);
      EXPECT_NE(text.find(roff), std::string::npos) << t << ": " << help.substr(at, end - at) << " is not in " << page;
      ++options;
    }
    EXPECT_GE(options, 3u) << t;
  }
}

// The binary prints exactly the committed description of every golden sample (formats/samples).
TEST(Tools, MmmInfoPrintsTheCommittedJsonOfEverySample) {
  for (const auto& [name, bytes] : test::goldenSamples()) {
    const auto r = run(toolPath("mmm-info") + " --json --full " + name, kSamples.string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out, test::slurp(kSamples / (name + ".json"))) << "mmm-info --json --full " << name;
  }
}

// Runs a tool directly (no shell in between, so that the peak resident memory wait4 reports is the
// tool's own); returns the exit code and that peak in KiB. Output goes to /dev/null.
std::pair<int, long> runMeasured(const std::vector<std::string>& args) {
  const pid_t pid = test::spawn(args);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, usage.ru_maxrss};
}

// The limits tests' check: `args` exits 65 with a peak memory within 4 MiB of `baseline_kib`, what the
// same tool took to refuse an input at once (`baseline_what`).
void expectRefusedWithinFourMiB(const std::vector<std::string>& args, long baseline_kib, const std::string& what,
                                const std::string& baseline_what) {
  const auto [code, peak] = runMeasured(args);
  EXPECT_EQ(code, 65) << what;
  EXPECT_LE(peak, baseline_kib + 4096) << what << ": " << peak << " KiB at the peak, " << baseline_kib << " KiB refusing "
                                       << baseline_what;
}

// Files of 100 to 250 bytes that declare a billion records (or 4 GiB of payload): libraries (VVEC,
// FRNT, CLST, VIEW, SVPT), missions (routes, visits), a route (visits), a packet (ZPLY): every tool
// that reads them refuses them with 65 before allocating, within 4 MiB of the same tool's peak memory
// on a bare header (issue 11's limits).
TEST(Tools, HugeDeclaredCountsAreRefusedWithinAFewMegabytes) {
  test::TempDir d;
  namespace fmt = formats;
  // Empty SFI chunks as the writer makes them (valid parameters, count 0), to patch or to precede.
  fmt::SfiRecords none;
  none.has_clusters = none.has_viewpoints = true;
  const std::map<fmt::ChunkType, Bytes> empty = {{fmt::kClusterChunk, fmt::encodeClusters(none)},
                                                 {fmt::kClusterOfChunk, fmt::encodeClusterOf(none)},
                                                 {fmt::kViewpointChunk, fmt::encodeViewpoints(none)},
                                                 {fmt::kSuperViewpointChunk, fmt::encodeSuperViewpoints(none)}};
  auto library = [&](fmt::ChunkType type, std::size_t count_at, std::size_t bytes) {
    fmt::ContainerWriter w(fmt::Kind::library);
    w.add(fmt::kLibraryHeaderChunk, fmt::encodeLibraryHeader({}));
    Bytes payload = empty.count(type) ? empty.at(type) : Bytes(bytes, 0);
    EXPECT_EQ(payload.size(), count_at + 4);
    const std::uint32_t billion = 1000000000u;
    std::memcpy(payload.data() + count_at, &billion, 4);
    // The chunks a reader wants before this one, empty (count 0), so that the count is what it refuses.
    if (type != fmt::kVersionVectorChunk) w.add(fmt::kVersionVectorChunk, Bytes(4, 0));
    if (type == fmt::kClusterChunk || type == fmt::kViewpointChunk || type == fmt::kSuperViewpointChunk)
      w.add(fmt::kFrontierChunk, Bytes(4, 0));
    if (type == fmt::kViewpointChunk || type == fmt::kSuperViewpointChunk) {
      w.add(fmt::kClusterChunk, empty.at(fmt::kClusterChunk));
      w.add(fmt::kClusterOfChunk, empty.at(fmt::kClusterOfChunk));
    }
    w.add(type, payload);
    return w.finish();
  };
  std::vector<std::pair<std::string, Bytes>> files = {
      {"vvec.mmm", library(fmt::kVersionVectorChunk, 0, 4)},  {"frnt.mmm", library(fmt::kFrontierChunk, 0, 4)},
      {"clst.mmm", library(fmt::kClusterChunk, 32, 36)},       {"view.mmm", library(fmt::kViewpointChunk, 32, 36)},
      {"svpt.mmm", library(fmt::kSuperViewpointChunk, 0, 4)}};
  auto withCount = [](std::size_t bytes, std::size_t count_at, std::vector<std::pair<std::size_t, double>> doubles = {}) {
    Bytes payload(bytes, 0);
    const std::uint32_t billion = 1000000000u;
    std::memcpy(payload.data() + count_at, &billion, 4);
    for (const auto& [at, v] : doubles) std::memcpy(payload.data() + at, &v, 8);
    return payload;
  };
  // A mission whose header declares a billion routes, and one whose route declares a billion
  // visits (speed 1 m/s at byte 4, so that the count is what is wrong).
  fmt::ContainerWriter m1(fmt::Kind::mission);
  m1.add(plan::kMissionChunk, withCount(88, 84));
  files.push_back({"mission-routes.mmm", m1.finish()});
  fmt::ContainerWriter m2(fmt::Kind::mission);
  Bytes header(88, 0);
  const std::uint32_t one = 1;
  std::memcpy(header.data() + 84, &one, 4);
  m2.add(plan::kMissionChunk, header);
  Bytes route = withCount(40, 20, {{4, 1.0}});
  std::memcpy(route.data(), &one, 4);
  m2.add(plan::kMissionRouteChunk, route);
  files.push_back({"mission-visits.mmm", m2.finish()});
  // A lonely route declaring a billion visits.
  fmt::ContainerWriter r(fmt::Kind::route);
  r.add(plan::kLonelyRouteChunk, withCount(96, 88));
  files.push_back({"route.mmm", r.finish()});
  // A packet whose packed polytopes claim a billion polytopes and a gigabyte inflated.
  fmt::ContainerWriter pk(fmt::Kind::packet);
  pk.add(fmt::kLibraryHeaderChunk, fmt::encodeLibraryHeader({}));
  pk.add(fmt::kPacketHeaderChunk, Bytes(8, 0));
  pk.add(fmt::kVersionVectorChunk, Bytes(4, 0));
  pk.add(fmt::kBaseVersionChunk, Bytes(4, 0));
  Bytes zpol = withCount(16, 0);
  std::memcpy(zpol.data() + 4, zpol.data(), 4);
  pk.add(fmt::kPackedPolytopesChunk, zpol);
  files.push_back({"packet.mmm", pk.finish()});
  // A chunk that declares 4 GiB.
  Bytes big = files[0].second;
  const std::uint32_t length = 0xFFFFFFF0u;
  std::memcpy(big.data() + fmt::kHeaderSize, &length, 4);
  files.push_back({"chunk.mmm", big});
  for (const auto& [name, bytes] : files) {
    EXPECT_LE(bytes.size(), 250u) << name;
    test::spit(d / name, bytes);
  }
  // Each tool's own baseline: the same command on a file that is only a container header (refused
  // at once, having read 20 bytes).
  test::spit(d / "bare.mmm", ByteSpan(files[0].second).subspan(0, fmt::kHeaderSize));
  auto command = [&](const std::string& tool, const std::string& file) -> std::vector<std::string> {
    if (tool == "mmm-info") return {toolPath(tool), file};
    if (tool == "mmm-merge") return {toolPath(tool), (kSamples / "library.mmm").string(), file, "-o", d / "x.mmm"};
    if (tool == "mmm-render") return {toolPath(tool), file, "-o", d / "x.png"};
    return {toolPath(tool), file, "-o", d / (tool == "mmm-export" ? "x.ply" : "x.mmm")};
  };
  for (const std::string tool : {"mmm-info", "mmm-export", "mmm-merge", "mmm-cluster", "mmm-viewpoint", "mmm-render"}) {
    const auto [bare, baseline] = runMeasured(command(tool, d / "bare.mmm"));
    ASSERT_EQ(bare, 65) << tool;
    ASSERT_GT(baseline, 0);
    for (const auto& [name, bytes] : files)
      expectRefusedWithinFourMiB(command(tool, d / name), baseline, tool + " " + name, "a bare header");
  }
  EXPECT_FALSE(test::fs::exists(d / "x.ply"));
  EXPECT_FALSE(test::fs::exists(d / "x.mmm"));
  EXPECT_FALSE(test::fs::exists(d / "x.png"));
  // mmm-info names the problem in each (so the count, not something before it, is what was refused).
  for (const auto& [name, bytes] : files) {
    const auto r = run(toolPath("mmm-info") + " " + (d / name));
    EXPECT_EQ(r.code, 65) << name;
    EXPECT_NE(r.err.find("limit"), std::string::npos) << name << ": " << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
  }
}

// The map readers: a PLY (ascii and binary), a PCD and an OctoMap tree, each a hundred-odd bytes that
// declare a billion points or nodes, refused with exit 65 by every tool that reads maps, within a few
// megabytes of what the same tool uses to refuse an empty file (PCL's readers would allocate what the
// header declares: 12 GB; the headers are checked against the bytes present first).
TEST(Tools, MapsDeclaringHugeCountsAreRefusedWithinAFewMegabytes) {
  test::TempDir d;
  const std::string xyz = "property float x\nproperty float y\nproperty float z\nend_header\n";
  const std::string twelve(12, '\0');
  const std::vector<std::pair<std::string, std::string>> files = {
      {"huge-ascii.ply", "ply\nformat ascii 1.0\nelement vertex 1000000000\n" + xyz + "0 0 0\n"},
      {"huge-binary.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\n" + xyz + twelve},
      {"short-binary.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 100000000\n" + xyz + twelve},
      {"huge.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000000\n"
                   "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000000000\nDATA binary\n" + twelve},
      {"huge.bt", "# Octomap OcTree binary file\nid OcTree\nsize 1000000000\nres 0.1\ndata\n" + std::string(2, '\xff')}};
  for (const auto& [name, text] : files) {
    EXPECT_LE(text.size(), 250u) << name;
    test::spit(d / name, ByteSpan(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
  }
  auto command = [&](const std::string& tool, const std::string& file) -> std::vector<std::string> {
    if (tool == "mmm-info") return {toolPath(tool), file};
    if (tool == "mmm-star") return {toolPath(tool), "--map", file, "--pose", "0,0,0", "-o", d / "x.mmm"};
    return {toolPath(tool), "--world", file, "--robots", "2", "--json", d / "x.json"};
  };
  for (const std::string tool : {"mmm-info", "mmm-star", "mmm-sim"}) {
    std::map<std::string, long> baselines;  // by extension
    for (const auto& [name, text] : files) {
      // The tool's baseline: the same command on an empty file of the same kind (refused at once).
      const std::string ext = test::fs::path(name).extension().string();
      if (!baselines.count(ext)) {
        const std::string empty = d / ("empty" + ext);
        test::spit(empty, ByteSpan());
        const auto [bare, baseline] = runMeasured(command(tool, empty));
        ASSERT_EQ(bare, 65) << tool << " " << empty;
        baselines[ext] = baseline;
      }
      expectRefusedWithinFourMiB(command(tool, d / name), baselines[ext], tool + " " + name, "an empty file");
    }
  }
  EXPECT_FALSE(test::fs::exists(d / "x.mmm"));
  EXPECT_FALSE(test::fs::exists(d / "x.json"));
  // The message names the file and what was wrong with it.
  for (const auto& [name, text] : files) {
    const auto r = run(toolPath("mmm-info") + " " + (d / name));
    EXPECT_EQ(r.code, 65) << name;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    EXPECT_TRUE(r.err.find("limit") != std::string::npos || r.err.find("truncated") != std::string::npos) << name << ": " << r.err;
  }
}

TEST(Tools, ReadmeShowsEachToolsHelpVerbatim) {
  const std::string readme = test::slurp(test::fs::path(MMM_SOURCE_DIR) / "README.md");
  for (const auto& t : kTools) {
    const auto r = run(toolPath(t) + " --help");
    const std::string block = "<!-- help:" + t + " -->\n```\n" + r.out + "```\n<!-- /help -->";
    EXPECT_NE(readme.find(block), std::string::npos)
        << "README.md's --help block for " << t << " is stale: run scripts/update-readme-help.sh";
  }
  for (const std::string sub : {"meeting", "lonely", "matrix"}) {
    const auto r = run(toolPath("mmm-plan") + " " + sub + " --help");
    EXPECT_EQ(r.code, 0);
    const std::string block = "<!-- help:mmm-plan " + sub + " -->\n```\n" + r.out + "```\n<!-- /help -->";
    EXPECT_NE(readme.find(block), std::string::npos) << "README.md's --help block for mmm-plan " << sub << " is stale";
  }
}

TEST(Tools, BadUsageIsExit64WithTheToolsName) {
  for (const auto& t : kTools) {
    const auto r = run(toolPath(t) + " --no-such-option");
    EXPECT_EQ(r.code, 64) << t;
    EXPECT_EQ(r.err.rfind(t + ": error: ", 0), 0u) << r.err;
    EXPECT_EQ(r.out, "");
  }
  EXPECT_EQ(run(toolPath("mmm-info")).code, 64);
  EXPECT_EQ(run(toolPath("mmm-world") + " --size 1x2 -o /tmp/x.bt").code, 64);
  EXPECT_EQ(run(toolPath("mmm-world") + " --size 100x100x3 -o /tmp/x.txt").code, 64);
  EXPECT_EQ(run(toolPath("mmm-world") + " --size nanx100x3 -o /tmp/x.bt").code, 64);
}

TEST(MmmInfo, MissingInputIs66AndCorruptInputIs65) {
  auto r = run(toolPath("mmm-info") + " /nonexistent/file.mmm");
  EXPECT_EQ(r.code, 66);
  EXPECT_NE(r.err.find("/nonexistent/file.mmm"), std::string::npos);
  test::TempDir d;
  const auto samples = test::goldenSamples();
  Bytes b = samples[0].second;
  b[40] ^= 4;
  test::spit(d / "bad.mmm", b);
  r = run(toolPath("mmm-info") + " --json " + (d / "bad.mmm"));
  EXPECT_EQ(r.code, 65);
  EXPECT_EQ(r.out, "");  // nothing half-printed
  EXPECT_NE(r.err.find("bad.mmm: byte "), std::string::npos) << r.err;
  test::spit(d / "empty.mmm", ByteSpan());
  EXPECT_EQ(run(toolPath("mmm-info") + " " + (d / "empty.mmm")).code, 65);
}

// Every truncation and 200 seeded bit flips of the samples are refused by the reader mmm-info uses
// (in process: a process each is slow under the sanitizers); a few of each go through the tool for
// its exit code and message.
TEST(MmmInfo, EveryTruncationAndSeededCorruptionExits65) {
  test::TempDir d;
  const auto samples = test::goldenSamples();
  auto refused = [](const Bytes& b, const std::string& what) {
    try {
      info::describeFile(b, "t.mmm", {});
      ADD_FAILURE() << what << " accepted";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("t.mmm"), std::string::npos) << e.what();
    }
  };
  std::mt19937_64 rng(42);
  std::vector<std::pair<Bytes, std::string>> through_tool;
  for (const auto& [name, bytes] : samples)
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      // A stream cut exactly between its containers is a valid shorter stream.
      if (name == "stream.mmm" && n == formats::parseStream(bytes, name).front().size) continue;
      const Bytes cut(bytes.begin(), bytes.begin() + std::ptrdiff_t(n));
      refused(cut, name + " truncated to " + std::to_string(n));
      if (rng() % 200 == 0) through_tool.emplace_back(cut, name + " truncated to " + std::to_string(n));
    }
  for (int i = 0; i < 200; ++i) {
    const auto& [name, bytes] = samples[rng() % samples.size()];
    Bytes b = bytes;
    b[rng() % b.size()] ^= std::uint8_t(1u << (rng() % 8));
    refused(b, name + " flip " + std::to_string(i));
    if (i % 20 == 0) through_tool.emplace_back(b, name + " flip " + std::to_string(i));
  }
  ASSERT_GE(through_tool.size(), 10u);
  for (const auto& [b, what] : through_tool) {
    test::spit(d / "t.mmm", b);
    const auto r = run(toolPath("mmm-info") + " --json " + (d / "t.mmm"));
    EXPECT_EQ(r.code, 65) << what << ": " << r.err;
    EXPECT_NE(r.err.find("t.mmm"), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "") << what;
  }
}

TEST(MmmInfo, ReadsFromStdin) {
  const auto r = run("cat " + (kSamples / "library.mmm").string() + " | " + toolPath("mmm-info") + " --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "library");
  EXPECT_EQ(j["file"], "<stdin>");
  EXPECT_EQ(j["counts"]["polytopes"], 2);
}

TEST(MmmInfo, SeveralFilesGiveAnArray) {
  const auto r = run(toolPath("mmm-info") + " --json polytope.mmm stream.mmm", kSamples.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.is_array());
  EXPECT_EQ(j[1]["kind"], "stream");
  EXPECT_EQ(j[1]["counts"]["polytopes"], 2);
  const auto text = run(toolPath("mmm-info") + " polytope.mmm stream.mmm", kSamples.string());
  EXPECT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("polytope.mmm: mmm polytope 1." + std::to_string(formats::kMinor)), std::string::npos) << text.out;
}

struct DataCase {
  std::string file, format, encoding;
  double resolution;
  std::size_t points;      // clouds
  std::size_t occupied;    // trees: leaves
  std::size_t free;
  Vec3 extent;             // from ../shared/data/README.md
};

TEST(MmmInfo, ReadsEveryFileOfTheSharedDataWithTheRightFigures) {
  const std::vector<DataCase> cases = {
      {"fr_078_tidyup.bt", "octomap-bt", "OcTree", 0.05, 0, 234303, 929598, Vec3(12.8, 14.0, 4.7)},
      {"office_surface.pcd", "pcd", "ascii", 0.1, 118787, 0, 0, Vec3(19.4, 28.5, 3.2)},
      {"pillar.pcd", "pcd", "ascii", 0.1, 144640, 0, 0, Vec3(14.5, 27.4, 3.9)},
      {"room_scan1.pcd", "pcd", "binary_compressed", 0.1, 112586, 0, 0, Vec3(29.3, 14.5, 3.1)},
      {"room_scan2.pcd", "pcd", "binary_compressed", 0.1, 112624, 0, 0, Vec3(24.9, 21.0, 3.6)},
  };
  for (const auto& c : cases) {
    if (!test::fs::exists(test::dataDir() / c.file)) GTEST_SKIP() << "shared data missing: " << c.file;
    const auto r = run(toolPath("mmm-info") + " --json " + (test::dataDir() / c.file).string());
    ASSERT_EQ(r.code, 0) << c.file << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["format"], c.format) << c.file;
    EXPECT_EQ(j["encoding"], c.encoding) << c.file;
    EXPECT_DOUBLE_EQ(j["resolution"].get<double>(), c.resolution) << c.file;
    if (c.points) {
      EXPECT_EQ(j["counts"]["points"], c.points) << c.file;
      // The README rounds the scans to "~112,600 points".
      EXPECT_EQ(j["fields"], nlohmann::json::array({"x", "y", "z"}));
    } else {
      EXPECT_EQ(j["counts"]["occupied_leaves"], c.occupied);
      EXPECT_EQ(j["counts"]["free_leaves"], c.free);
    }
    for (int a = 0; a < 3; ++a) {
      const double ext = j["bounds"]["max"][a].get<double>() - j["bounds"]["min"][a].get<double>();
      EXPECT_NEAR(ext, c.extent[a], 0.06) << c.file << " axis " << a;
    }
  }
}

TEST(MmmInfo, DescribesMapsFromStdin) {
  MMM_REQUIRE_DATA("fr_078_tidyup.bt");
  for (const char* f : {"fr_078_tidyup.bt", "room_scan1.pcd"}) {
    const auto r = run(toolPath("mmm-info") + " --json - < " + (test::dataDir() / f).string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["file"], "<stdin>");
  }
}

TEST(MmmWorld, SameArgumentsSameBytesAndAValidSummary) {
  test::TempDir d;
  const std::string args = " --size 30x20x3 --obstacles 20 --seed 9 ";
  for (const char* ext : {"bt", "pcd", "ply"}) {
    const std::string a = d / (std::string("a.") + ext), b = d / (std::string("b.") + ext);
    ASSERT_EQ(run(toolPath("mmm-world") + args + "-o " + a + " --json " + (d / "s.json")).code, 0);
    ASSERT_EQ(run(toolPath("mmm-world") + args + "-o " + b).code, 0);
    EXPECT_EQ(test::slurpBytes(a), test::slurpBytes(b)) << ext;
    const auto s = nlohmann::json::parse(test::slurp(d / "s.json"));
    EXPECT_EQ(s["tool"], "mmm-world");
    EXPECT_EQ(s["counts"]["pillars"].get<double>() + s["counts"]["boxes"].get<double>() +
                  s["counts"]["obstacles_skipped"].get<double>(),
              20);
    // mmm-info reads what mmm-world wrote.
    const auto info = run(toolPath("mmm-info") + " --json " + a);
    ASSERT_EQ(info.code, 0) << info.err;
    const auto j = nlohmann::json::parse(info.out);
    EXPECT_EQ(j["counts"]["voxels_occupied"].get<double>(), s["counts"]["voxels_occupied"].get<double>()) << ext;
  }
  const std::string c = d / "c.bt";
  ASSERT_EQ(run(toolPath("mmm-world") + " --size 30x20x3 --obstacles 20 --seed 10 -o " + c).code, 0);
  EXPECT_NE(test::slurpBytes(d / "a.bt"), test::slurpBytes(c));
}

TEST(MmmWorld, StdoutNeedsAFormatAndUnwritableOutputIs73) {
  test::TempDir d;
  auto r = run(toolPath("mmm-world") + " --size 20x20x3 -o - --format bt | " + toolPath("mmm-info") + " --json -");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(run(toolPath("mmm-world") + " --size 20x20x3 -o -").code, 64);
  r = run(toolPath("mmm-world") + " --size 20x20x3 -o /nonexistent-dir/w.bt");
  EXPECT_EQ(r.code, 73);
  EXPECT_NE(r.err.find("/nonexistent-dir/w.bt"), std::string::npos);
  // A failed call leaves the previous output as it was.
  const std::string w = d / "w.bt";
  ASSERT_EQ(run(toolPath("mmm-world") + " --size 20x20x3 -o " + w).code, 0);
  const Bytes before = test::slurpBytes(w);
  EXPECT_EQ(run(toolPath("mmm-world") + " --size 20x20x3 --resolution 0 -o " + w).code, 64);
  EXPECT_EQ(test::slurpBytes(w), before);
  std::size_t files = 0;
  for (auto& e : test::fs::directory_iterator(d.path)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

}  // namespace
}  // namespace mmm
