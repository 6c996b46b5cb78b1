#pragma once
// Helpers shared by the tests: running the built tools, temporary folders, the shared data folder.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/bytes.hpp"

namespace mmm::test {

namespace fs = std::filesystem;

inline std::string toolPath(const std::string& name) { return std::string(MMM_TOOLS_DIR) + "/" + name; }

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

}  // namespace mmm::test
