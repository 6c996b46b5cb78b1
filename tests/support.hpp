#pragma once
#include <unistd.h>
// Helpers shared by the tests: running the built tools, temporary folders, the shared data folder.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <cstring>
#include <fstream>
#include <map>
#include <vector>
#include <sstream>
#include <string>

#include "core/bytes.hpp"

namespace mmm::test {

namespace fs = std::filesystem;

inline std::string toolPath(const std::string& name) { return std::string(MMM_TOOLS_DIR) + "/" + name; }

// The size of the heaviest randomised tests (trajectories, poses, probe points) as a share of their
// full size: MMM_TEST_SCALE (0.05 to 1, default 1). The sanitizer pass of scripts/test.sh runs the
// same tests at a smaller size, since ASan makes them several times slower; the release pass runs
// them whole.
inline double testScale() {
  const char* s = std::getenv("MMM_TEST_SCALE");
  if (!s) return 1.0;
  const double v = std::atof(s);
  return v > 0 ? std::min(1.0, std::max(0.05, v)) : 1.0;
}
#ifdef MMM_ROUND_DIR
// A file of the round that tests/CMakeLists.txt runs once for the tools' tests (pipelines/world-round.sh).
inline std::string roundFile(const std::string& f) { return std::string(MMM_ROUND_DIR) + "/" + f; }
#endif

// `n` scaled, at least `least`.
inline int scaled(int n, int least = 1) { return std::max(least, int(std::lround(n * testScale()))); }

// ../shared/data beside the project, or $MMM_DATA_DIR.
inline fs::path dataDir() {
  if (const char* d = std::getenv("MMM_DATA_DIR"); d && *d) return d;
  return fs::path(MMM_SOURCE_DIR) / ".." / "shared" / "data";
}
#define MMM_REQUIRE_DATA(file)                                                                   \
  do {                                                                                           \
    if (!std::filesystem::exists(::mmm::test::dataDir() / (file)))                              \
      GTEST_SKIP() << "shared data " << (file) << " not found in " << ::mmm::test::dataDir()     \
                   << " (set MMM_DATA_DIR)";                                                      \
  } while (0)

struct TempDir {
  fs::path path;
  TempDir() {
    std::string t = (fs::temp_directory_path() / "mmm-test-XXXXXX").string();
    path = mkdtemp(t.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

struct RunResult {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline Bytes slurpBytes(const fs::path& p) {
  const std::string s = slurp(p);
  return Bytes(s.begin(), s.end());
}

inline void spit(const fs::path& p, ByteSpan b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

// Runs a shell command line; captures stdout and stderr separately.
// Starts a program directly (no shell in between, so that its pid, its signals and the resource use
// wait4 reports are its own), with stdout and stderr sent to /dev/null and, when `stdin_fd` is
// given, that descriptor as its stdin (the child closes `close_fd`, the pipe's other end); returns its pid.
inline pid_t spawn(const std::vector<std::string>& args, int stdin_fd = -1, int close_fd = -1) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (stdin_fd >= 0) {
      dup2(stdin_fd, 0);
      close(stdin_fd);
    }
    if (close_fd >= 0) close(close_fd);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

inline RunResult run(const std::string& cmd, const std::string& cwd = "") {
  TempDir t;
  const std::string out = t / "out", err = t / "err";
  std::string full = (cwd.empty() ? "" : "cd '" + cwd + "' && ") + "(" + cmd + ") >'" + out + "' 2>'" + err + "' </dev/null";
  if (cmd.find(" < ") != std::string::npos || cmd.find('|') != std::string::npos)
    full = (cwd.empty() ? "" : "cd '" + cwd + "' && ") + "(" + cmd + ") >'" + out + "' 2>'" + err + "'";
  const int status = std::system(full.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// A second reader of our PLY files (independent of lib/export): the header, then every element's
// binary little-endian records as the header declares them (scalars uchar, char, short, ushort,
// int, uint, float, double; lists with a uchar count). Values by element and property name; list
// properties are skipped. `complete` is false when bytes are missing or left over.
struct PlyData {
  struct Element {
    std::size_t count = 0;
    std::map<std::string, std::vector<double>> values;
  };
  std::map<std::string, Element> elements;
  std::vector<std::string> order;  // element names as declared
  bool complete = false;
};
inline PlyData readPlyData(const fs::path& path) {
  const std::string s = slurp(path);
  PlyData out;
  const std::size_t end = s.find("end_header\n");
  if (s.rfind("ply\nformat binary_little_endian 1.0\n", 0) != 0 || end == std::string::npos) return out;
  struct Prop {
    std::string name, type;
    bool list = false;
  };
  std::map<std::string, std::vector<Prop>> props;
  std::istringstream h(s.substr(0, end));
  std::string line, element;
  while (std::getline(h, line)) {
    std::istringstream l(line);
    std::string w;
    l >> w;
    if (w == "element") {
      std::size_t n = 0;
      l >> element >> n;
      out.elements[element].count = n;
      out.order.push_back(element);
    } else if (w == "property") {
      Prop p;
      l >> p.type;
      if (p.type == "list") {
        std::string count_type;
        l >> count_type >> p.type;
        p.list = true;
      }
      l >> p.name;
      props[element].push_back(p);
    }
  }
  auto size = [](const std::string& t) -> std::size_t {
    if (t == "uchar" || t == "char") return 1;
    if (t == "short" || t == "ushort") return 2;
    if (t == "double") return 8;
    return 4;
  };
  auto value = [&](const std::string& t, std::size_t at) -> double {
    if (t == "uchar") return std::uint8_t(s[at]);
    if (t == "char") return std::int8_t(s[at]);
    std::uint8_t b[8];
    std::memcpy(b, s.data() + at, size(t));
    if (t == "short") { std::int16_t v; std::memcpy(&v, b, 2); return v; }
    if (t == "ushort") { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
    if (t == "int") { std::int32_t v; std::memcpy(&v, b, 4); return v; }
    if (t == "uint") { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
    if (t == "float") { float v; std::memcpy(&v, b, 4); return v; }
    double v;
    std::memcpy(&v, b, 8);
    return v;
  };
  std::size_t pos = end + 11;
  for (const auto& name : out.order) {
    auto& e = out.elements[name];
    for (std::size_t i = 0; i < e.count; ++i)
      for (const auto& p : props[name]) {
        if (p.list) {
          if (pos >= s.size()) return out;
          pos += 1 + size(p.type) * std::size_t(std::uint8_t(s[pos]));
          continue;
        }
        if (pos + size(p.type) > s.size()) return out;
        e.values[p.name].push_back(value(p.type, pos));
        pos += size(p.type);
      }
  }
  out.complete = pos == s.size();
  return out;
}

}  // namespace mmm::test
