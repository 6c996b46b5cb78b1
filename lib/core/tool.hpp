#pragma once
// The one tool skeleton (after PDAL's kernels): each tools/*.cpp declares its options on cli(),
// then calls run() with a validation step and an execute step. run() is the single place that
// turns exceptions into `mmm-x: error: ...` on stderr and a sysexits code (DESIGN.md section 2).
#include <chrono>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "core/options.hpp"

namespace mmm {

const char* version();

class Tool {
 public:
  // `json_summary`: add the common `--json PATH` option (mmm-info uses --json as a flag instead).
  Tool(std::string name, std::string description, bool json_summary = true);
  ~Tool();

  Command& cli() { return cli_; }
  const std::string& name() const { return name_; }

  // What goes into the --json summary: "inputs", "counts", "timings_ms", "warnings" and anything else.
  nlohmann::json& summary() { return summary_; }
  void addInput(const std::string& path) { summary_["inputs"].push_back(path); }
  void setCount(const std::string& key, const nlohmann::json& value) { summary_["counts"][key] = value; }
  void setTiming(const std::string& key, double ms) { summary_["timings_ms"][key] = ms; }
  // Prints `mmm-x: warning: ...` on stderr and records it in the summary.
  void warn(const std::string& message);

  // Parses, validates, executes; returns the process exit code.
  int run(int argc, char** argv, const std::function<void()>& validate, const std::function<void()>& execute);

 private:
  std::string name_;
  std::unique_ptr<CLI::App> app_;
  Command cli_;
  nlohmann::json summary_;
  std::string json_path_;
};

// Milliseconds since `start`, for the summaries.
inline double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace mmm
