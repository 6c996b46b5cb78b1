// mmm-sim as users run it: run.json and --record on a world file; the shell replay of a recorded
// round (pipelines/explore-round.sh, through robot-step.sh and meeting.sh) gives the simulator's
// library and mission bytes; bad options and worlds get their exit codes and write nothing.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <set>

#include "png_reader.hpp"
#include "support.hpp"

namespace mmm {
namespace {

using test::run;
using test::toolPath;

TEST(MmmSim, RunJsonAndTheRecordOfARound) {
  test::TempDir dir;
  const std::string world = dir / "w.bt", rec = dir / "rec";
  ASSERT_EQ(run(toolPath("mmm-world") + " --size 30x30x3 --obstacles 8 --seed 3 -o " + world).code, 0);  // two meetings before all is seen
  const auto r = run(toolPath("mmm-sim") + " --world " + world + " --robots 2 --sense-every 3 --target 1 --stop-after-meetings 2 --record " +
                     rec + " --json " + (dir / "run.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 robots: not finished (meetings)"), std::string::npos) << r.out;
  const auto run_json = nlohmann::json::parse(test::slurp(dir / "run.json"));
  ASSERT_EQ(run_json["meetings"].size(), 2u);
  EXPECT_EQ(run_json["end"], "meetings");
  for (const char* f : {"events.txt", "meetings/001-mission.mmm", "meetings/001-robots.json", "meetings/001-robot-1.mmm",
                        "meetings/001-robot-2.mmm", "meetings/002-mission.mmm", "meetings/002-robot-2.mmm"})
    EXPECT_TRUE(test::fs::exists(test::fs::path(rec) / f)) << f;
  // Every recorded file is read back by mmm-info.
  for (const char* f : {"001-mission.mmm", "002-robot-1.mmm"}) {
    const auto info = run(toolPath("mmm-info") + " " + rec + "/meetings/" + f);
    EXPECT_EQ(info.code, 0) << f << ": " << info.err;
  }
  // The replay with the binaries alone: the same bytes for both libraries and the mission at both
  // meetings, and for every lonely route planned (routes/, one a plan event).
  const auto replay = run("MMM_BIN=" + std::string(MMM_TOOLS_DIR) + " bash " + std::string(MMM_SOURCE_DIR) + "/pipelines/explore-round.sh " +
                          world + " " + rec + " " + (dir / "replay"));
  EXPECT_EQ(replay.code, 0) << replay.err;
  const auto plans = std::distance(test::fs::directory_iterator(test::fs::path(rec) / "routes"), test::fs::directory_iterator());
  EXPECT_GT(plans, 4);
  std::string events = test::slurp(rec + "/events.txt");
  std::size_t plan_events = 0;
  for (std::size_t at = events.find("\nplan "); at != std::string::npos; at = events.find("\nplan ", at + 1)) ++plan_events;
  EXPECT_EQ(std::size_t(plans), plan_events);
  const std::string all = std::to_string(6 + plans);
  EXPECT_NE(replay.err.find(all + " of " + all + " libraries, missions and routes have the simulator's bytes"), std::string::npos) << replay.err;
  // The comparison can fail: a library and a route altered in the record are reported (on the first
  // meeting and the first plan after it alone, for time).
  const std::string rec2 = dir / "rec2";
  test::fs::copy(rec, rec2, test::fs::copy_options::recursive);
  const std::size_t first_plan = events.find("\nplan ");
  ASSERT_NE(first_plan, std::string::npos);
  events = events.substr(0, events.find('\n', first_plan + 1) + 1);  // up to the first meeting and the plan after it
  test::spit(rec2 + "/events.txt", ByteSpan(reinterpret_cast<const std::uint8_t*>(events.data()), events.size()));
  std::string route1;
  for (const auto& e : test::fs::directory_iterator(test::fs::path(rec2) / "routes"))
    if (e.path().filename().string().rfind("00000-", 0) == 0) route1 = e.path().string();
  ASSERT_FALSE(route1.empty());
  for (const std::string& f : {rec2 + "/meetings/001-robot-1.mmm", route1}) {
    auto bytes = test::slurpBytes(f);
    bytes[bytes.size() / 2] ^= 1;
    test::spit(f, bytes);
  }
  const auto bad = run("MMM_BIN=" + std::string(MMM_TOOLS_DIR) + " bash " + std::string(MMM_SOURCE_DIR) + "/pipelines/explore-round.sh " +
                       world + " " + rec2 + " " + (dir / "replay2"));
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("001-robot-1.mmm differs"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("differs from " + route1), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("2 of 4 libraries, missions and routes"), std::string::npos) << bad.err;
}

// Three robots in the small world: robots 2 and 3 meet by accident at 6.5 s and robot 3 is released
// from the first mission; robots 1 and 2 then complete it early, without robot 3, whom nobody gave
// up. That meeting reports no robot presumed lost (it had listed robot 3, from robot 1's copy).
TEST(MmmSim, ARobotReleasedByAnAccidentalMeetingIsNotReportedLost) {
  test::TempDir dir;
  const auto r = run(toolPath("mmm-sim") + " --world small --world-seed 3 --robots 3 --seed 3 --stop-after-meetings 3 --json " + (dir / "run.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::slurp(dir / "run.json"));
  std::set<std::uint32_t> released;
  bool completed_without = false;
  for (const auto& m : j["meetings"]) {
    if (m["kind"] == "accidental")
      for (auto p : m["released"]) released.insert(p.get<std::uint32_t>());
    if (m["kind"] == "early" || m["kind"] == "mission") {
      const auto parts = m["participants"].get<std::vector<std::uint32_t>>();
      for (auto p : released) completed_without |= std::find(parts.begin(), parts.end(), p) == parts.end();
      EXPECT_TRUE(m["presumed_lost"].empty()) << "meeting " << m["id"] << ": " << m["presumed_lost"];
    }
  }
  EXPECT_TRUE(completed_without) << "no mission was completed without a robot an accidental meeting released: the test misses the case";
  for (const auto& rb : j["robots"]) EXPECT_TRUE(rb["presumes_lost"].empty()) << "robot " << rb["id"];
}

TEST(MmmSim, ADeterministicRunJsonOnStdoutAndAProgressBarOnlyOnATerminal) {
  test::TempDir dir;
  const std::string world = dir / "w.bt";
  ASSERT_EQ(run(toolPath("mmm-world") + " --size 14x14x3 --obstacles 4 --seed 5 -o " + world).code, 0);
  const std::string cmd = toolPath("mmm-sim") + " --world " + world + " --robots 2 --sense-every 3 --seed 4 --packet-loss 0.3 --json -";
  const auto a = run(cmd), b = run(cmd);
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  const auto j = nlohmann::json::parse(a.out);  // only run.json on stdout; the summary went to stderr
  EXPECT_TRUE(j["finished"].get<bool>());
  EXPECT_NE(a.err.find("exploration time"), std::string::npos);
  EXPECT_EQ(a.err.find("\r"), std::string::npos) << "a progress bar although stderr is not a terminal";
}

TEST(MmmSim, BadOptionsAndWorldsExitWithTheirCodes) {
  test::TempDir dir;
  const std::string world = dir / "w.bt";
  ASSERT_EQ(run(toolPath("mmm-world") + " --size 14x14x3 --obstacles 4 --seed 5 -o " + world).code, 0);
  const std::string sim = toolPath("mmm-sim") + " --world " + world;
  struct Case {
    std::string args;
    int code;
    std::string says;
  };
  const Case cases[] = {
      {" --robots 0", 64, "--robots"},
      {" --method frontier", 64, "--method"},
      {" --packet-loss 1", 64, "--packet-loss"},
      {" --fail-robot 3@10", 64, "--fail-robot"},
      {" --fail-robot 1x10", 64, "--fail-robot"},
      {" --start 0.05,0.05,0.05", 65, "not free"},
      {" --start 1,nan,1", 64, "--start"},
      {" --strategy middle", 64, "--strategy"},
      {" --speed 0", 64, "--speed"},
  };
  for (const auto& c : cases) {
    const auto r = run(sim + c.args + " --json " + (dir / "run.json"));
    EXPECT_EQ(r.code, c.code) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(test::fs::exists(dir / "run.json")) << c.args << ": wrote run.json";
  }
  auto missing = run(toolPath("mmm-sim") + " --world " + (dir / "absent.bt"));
  EXPECT_EQ(missing.code, 66) << missing.err;
  test::spit(dir / "cut.bt", ByteSpan(test::slurpBytes(world)).subspan(0, 200));
  auto cut = run(toolPath("mmm-sim") + " --world " + (dir / "cut.bt"));
  EXPECT_EQ(cut.code, 65) << cut.err;
  EXPECT_NE(cut.err.find("cut.bt"), std::string::npos) << cut.err;
}

using test::decodePng;
using test::Decoded;

TEST(MmmRender, PngAndSvgOfARunDecodeAtTheRequestedSizeAndShowIt) {
  test::TempDir dir;
  const std::string world = dir / "w.bt", run_json = dir / "run.json";
  ASSERT_EQ(run(toolPath("mmm-world") + " --size 16x12x3 --obstacles 5 --seed 3 -o " + world).code, 0);
  ASSERT_EQ(run(toolPath("mmm-sim") + " --world " + world + " --robots 2 --sense-every 3 --json " + run_json).code, 0);
  const auto png = run(toolPath("mmm-render") + " " + run_json + " -o " + (dir / "run.png") + " --pixels-per-metre 20");
  ASSERT_EQ(png.code, 0) << png.err;
  EXPECT_TRUE(png.out.empty()) << "nothing on stdout: " << png.out;
  const Decoded d = decodePng(dir / "run.png");
  // The floor plan (16 x 12 m at 20 px/m) plus 20 px margins and the legend below.
  EXPECT_EQ(d.width, 16 * 20 + 40);
  EXPECT_GE(d.height, 12 * 20 + 40);
  ASSERT_EQ(d.px.size(), std::size_t(d.width) * std::size_t(d.height));
  // Not blank: walls, robot 1's and robot 2's colours (Tableau blue and orange, tinted or not) all appear.
  std::set<std::array<std::uint8_t, 3>> colours(d.px.begin(), d.px.end());
  EXPECT_GT(colours.size(), 5u);
  EXPECT_TRUE(colours.count({70, 70, 70})) << "no walls";
  EXPECT_TRUE(colours.count({31, 119, 180})) << "no trajectory of robot 1";
  EXPECT_TRUE(colours.count({255, 127, 14})) << "no trajectory of robot 2";
  // The SVG is well-formed XML (Python's parser) with a trajectory per robot and a mark per meeting.
  const auto svg = run(toolPath("mmm-render") + " " + run_json + " -o " + (dir / "run.svg"));
  ASSERT_EQ(svg.code, 0) << svg.err;
  const auto xml = run("python3 -c \"import sys, xml.dom.minidom as m; d = m.parse(sys.argv[1]); "
                       "print(len(d.getElementsByTagName('polyline')), len(d.getElementsByTagName('circle')))\" " + (dir / "run.svg"));
  ASSERT_EQ(xml.code, 0) << xml.err;
  const auto parsed = nlohmann::json::parse(test::slurp(run_json));
  EXPECT_EQ(xml.out, std::to_string(parsed["robots"].size()) + " " + std::to_string(parsed["meetings"].size()) + "\n");
  // Bad input: not JSON, JSON without the floor plan, an unknown extension; nothing written.
  test::spit(dir / "bad.json", ByteSpan(reinterpret_cast<const std::uint8_t*>("{\"robots\": ["), 12));
  auto bad = run(toolPath("mmm-render") + " " + (dir / "bad.json") + " -o " + (dir / "bad.png"));
  EXPECT_EQ(bad.code, 65) << bad.err;
  EXPECT_NE(bad.err.find("bad.json"), std::string::npos) << bad.err;
  test::spit(dir / "plain.json", ByteSpan(reinterpret_cast<const std::uint8_t*>("{\"robots\": []}"), 15));
  bad = run(toolPath("mmm-render") + " " + (dir / "plain.json") + " -o " + (dir / "bad.png"));
  EXPECT_EQ(bad.code, 65) << bad.err;
  EXPECT_NE(bad.err.find("floor_plan"), std::string::npos) << bad.err;
  bad = run(toolPath("mmm-render") + " " + run_json + " -o " + (dir / "bad.gif"));
  EXPECT_EQ(bad.code, 64) << bad.err;
  EXPECT_FALSE(test::fs::exists(dir / "bad.png"));
  EXPECT_FALSE(test::fs::exists(dir / "bad.gif"));
  EXPECT_EQ(run(toolPath("mmm-render") + " " + (dir / "absent.json") + " -o " + (dir / "x.png")).code, 66);
}

}  // namespace
}  // namespace mmm
