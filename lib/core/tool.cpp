#include "core/tool.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <new>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/man_page.hpp"

namespace mmm {

const char* version() { return MMM_VERSION; }

Tool::Tool(std::string name, std::string description, bool json_summary)
    : name_(std::move(name)), app_(std::make_unique<CLI::App>(std::move(description), name_)), cli_(app_.get()) {
  app_->set_version_flag("--version", std::string(name_) + " " + MMM_VERSION, "Print the version and exit");
  if (json_summary)
    app_->add_option("--json", json_path_, "Write a machine-readable summary (tool, version, inputs, counts, "
                                          "timings, warnings) to PATH")
        ->type_name("PATH");
  summary_ = {{"tool", name_}, {"version", MMM_VERSION}, {"inputs", nlohmann::json::array()},
              {"counts", nlohmann::json::object()}, {"timings_ms", nlohmann::json::object()},
              {"warnings", nlohmann::json::array()}};
}

Tool::~Tool() = default;

void Tool::warn(const std::string& message) {
  std::cerr << name_ << ": warning: " << message << '\n';
  summary_["warnings"].push_back(message);
}

int Tool::run(int argc, char** argv, const std::function<void()>& validate, const std::function<void()>& execute) {
  // The build writes each tool's man page with this (tools/CMakeLists.txt); not in --help.
  if (argc == 2 && std::string(argv[1]) == "--help-man") {
    std::cout << manPage(*app_, MMM_VERSION);
    return 0;
  }
  try {
    try {
      app_->parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
      std::cout << app_->help();
      return 0;
    } catch (const CLI::CallForAllHelp&) {
      std::cout << app_->help("", CLI::AppFormatMode::All);
      return 0;
    } catch (const CLI::CallForVersion& v) {
      std::cout << v.what() << '\n';
      return 0;
    } catch (const CLI::ParseError& e) {
      throw UsageError(std::string(e.what()) + " (run with --help for usage)");
    }
    const auto start = std::chrono::steady_clock::now();
    if (validate) validate();
    execute();
    setTiming("total", msSince(start));
    if (!json_path_.empty()) {
      const std::string text = summary_.dump(2) + "\n";
      writeOutput(json_path_, ByteSpan(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), false);
    }
    return 0;
  } catch (const Error& e) {
    std::cerr << name_ << ": error: " << e.what() << '\n';
    return static_cast<int>(e.code());
  } catch (const std::bad_alloc&) {
    std::cerr << name_ << ": error: out of memory\n";
    return static_cast<int>(ExitCode::software);
  } catch (const std::exception& e) {
    std::cerr << name_ << ": error: internal error: " << e.what() << '\n';
    return static_cast<int>(ExitCode::software);
  }
}

}  // namespace mmm
