#include "core/options.hpp"

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>

namespace mmm {

Opt* Opt::required() {
  o_->required();
  return this;
}
Opt* Opt::capture_default_str() {
  o_->capture_default_str();
  return this;
}
Opt* Opt::check(const IsMember& m) {
  o_->check(CLI::IsMember(m.values));
  return this;
}
Opt* Opt::check(const Range& r) {
  if (r.integral) o_->check(CLI::Range(std::size_t(r.lo), std::size_t(r.hi)));
  else o_->check(CLI::Range(r.lo, r.hi));
  return this;
}
Opt* Opt::type_name(const std::string& name) {
  o_->type_name(name);
  return this;
}
Opt* Opt::delimiter(char c) {
  o_->delimiter(c);
  return this;
}

template <class T>
Opt Command::add_option(const std::string& names, T& variable, const std::string& description) {
  return Opt(app_->add_option(names, variable, description));
}
template Opt Command::add_option(const std::string&, std::string&, const std::string&);
template Opt Command::add_option(const std::string&, int&, const std::string&);
template Opt Command::add_option(const std::string&, unsigned&, const std::string&);
template Opt Command::add_option(const std::string&, long&, const std::string&);
template Opt Command::add_option(const std::string&, unsigned long&, const std::string&);
template Opt Command::add_option(const std::string&, float&, const std::string&);
template Opt Command::add_option(const std::string&, double&, const std::string&);
template Opt Command::add_option(const std::string&, std::vector<std::string>&, const std::string&);
template Opt Command::add_option(const std::string&, std::vector<double>&, const std::string&);
template Opt Command::add_option(const std::string&, std::optional<unsigned>&, const std::string&);

Opt Command::add_flag(const std::string& names, bool& variable, const std::string& description) {
  return Opt(app_->add_flag(names, variable, description));
}
Command* Command::add_subcommand(const std::string& name, const std::string& description) {
  return &subcommands_.emplace_back(app_->add_subcommand(name, description));
}
Command* Command::get_subcommand(const std::string& name) {
  for (auto& s : subcommands_)
    if (s.app_->get_name() == name) return &s;
  throw CLI::OptionNotFound(name);
}
void Command::require_subcommand(int n) { app_->require_subcommand(n); }
void Command::fallthrough() { app_->fallthrough(); }
std::size_t Command::count(const std::string& name) const { return app_->count(name); }
bool Command::parsed() const { return app_->parsed(); }

}  // namespace mmm
