#pragma once
// The tools' options, declared through a thin layer over CLI11 so that CLI11's header (about 8 s
// of compile time in every file that includes it, for the validators it defines) is compiled once,
// in core/options.cpp, not in every tool. The calls mirror CLI11's, so a tool reads as a CLI11
// program: add_option(names, variable, description)->required()->capture_default_str(), checks
// with mmm::IsMember and mmm::Range, flags, subcommands. --help is CLI11's own, unchanged.
#include <cstddef>
#include <deque>
#include <string>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace mmm {

// The values an option may take (CLI::IsMember).
struct IsMember {
  std::vector<std::string> values;
  IsMember(std::initializer_list<const char*> v) : values(v.begin(), v.end()) {}
  explicit IsMember(std::vector<std::string> v) : values(std::move(v)) {}
};
// The closed interval a number must lie in (CLI::Range); `integral` for counts, so that --help
// describes it as CLI11 does for integers.
struct Range {
  double lo, hi;
  bool integral;
  Range(double a, double b) : lo(a), hi(b), integral(false) {}
  Range(std::size_t a, std::size_t b) : lo(double(a)), hi(double(b)), integral(true) {}
};

// One declared option; each call returns it again, for chaining with ->.
class Opt {
 public:
  explicit Opt(CLI::Option* o) : o_(o) {}
  Opt* operator->() { return this; }
  Opt* required();
  Opt* capture_default_str();  // show the variable's initial value in --help as the default
  Opt* check(const IsMember& m);
  Opt* check(const Range& r);
  Opt* type_name(const std::string& name);
  Opt* delimiter(char c);

 private:
  CLI::Option* o_;
};

// A command line (a tool) or one of its subcommands.
class Command {
 public:
  explicit Command(CLI::App* app) : app_(app) {}
  // T: std::string, bool, int, unsigned, long, unsigned long, float, double, std::vector<std::string>,
  // std::vector<double>, std::optional<unsigned> (the types core/options.cpp instantiates).
  template <class T>
  Opt add_option(const std::string& names, T& variable, const std::string& description);
  Opt add_flag(const std::string& names, bool& variable, const std::string& description);
  Command* add_subcommand(const std::string& name, const std::string& description);
  Command* get_subcommand(const std::string& name);
  void require_subcommand(int n);
  void fallthrough();
  std::size_t count(const std::string& name) const;  // times the option was given
  bool parsed() const;                               // (a subcommand) chosen on the command line
  CLI::App& app() const { return *app_; }

 private:
  CLI::App* app_;
  std::deque<Command> subcommands_;  // stable addresses
};

}  // namespace mmm
