#include "core/man_page.hpp"

#include <sstream>

namespace mmm {
namespace {

// Text as roff: backslashes and hyphens escaped, no line starting with a control character.
std::string roff(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\') out += "\\e";
    else if (c == '-') out += "\\-";
    else out += c;
  }
  if (!out.empty() && (out[0] == '.' || out[0] == '\'')) out = "\\&" + out;
  return out;
}

void options(std::ostringstream& m, const CLI::App& app) {
  for (const CLI::Option* o : app.get_options()) {
    const std::string names = o->get_positional() ? o->get_name(true) : o->get_name(false, true);
    if (names.empty()) continue;  // hidden
    m << ".TP\n.B " << roff(names);
    const std::string type = o->get_type_name();
    if (!type.empty() && o->get_expected_max() != 0) m << " \\fI" << roff(type) << "\\fR";
    m << "\n" << roff(o->get_description());
    if (!o->get_default_str().empty()) m << " (default: " << roff(o->get_default_str()) << ")";
    if (o->get_required()) m << " (required)";
    m << "\n";
  }
}

std::string synopsis(const CLI::App& app) {
  std::string s = "[OPTIONS]";
  for (const CLI::Option* o : app.get_options([](const CLI::Option* p) { return p->get_positional(); })) {
    const std::string n = o->get_name(true);
    s += " " + (o->get_required() ? n : "[" + n + "]");
    if (o->get_expected_max() > 1) s += "...";
  }
  return s;
}

}  // namespace

std::string manPage(const CLI::App& app, const std::string& version) {
  std::ostringstream m;
  const std::string name = app.get_name(), description = app.get_description();
  std::string upper = name;
  for (auto& c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
  const auto stop = description.find(". ");
  std::string summary = description.substr(0, stop == std::string::npos ? description.size() : stop);
  if (!summary.empty() && summary.back() == '.') summary.pop_back();
  if (!summary.empty()) summary[0] = char(std::tolower(static_cast<unsigned char>(summary[0])));
  m << ".TH " << roff(upper) << " 1 \"\" \"mmm " << roff(version) << "\" \"mmm manual\"\n";
  m << ".SH NAME\n" << roff(name) << " \\- " << roff(summary) << "\n";
  const auto subs = app.get_subcommands([](const CLI::App*) { return true; });
  m << ".SH SYNOPSIS\n";
  if (subs.empty()) m << ".B " << roff(name) << "\n" << roff(synopsis(app)) << "\n";
  for (const CLI::App* sub : subs) m << ".B " << roff(name) << " " << roff(sub->get_name()) << "\n" << roff(synopsis(*sub)) << "\n.br\n";
  m << ".SH DESCRIPTION\n" << roff(description) << "\n";
  m << ".SH OPTIONS\n";
  options(m, app);
  for (const CLI::App* sub : subs) {
    m << ".SH " << roff(name) << " " << roff(sub->get_name()) << "\n" << roff(sub->get_description()) << "\n";
    options(m, *sub);
  }
  m << ".SH EXIT STATUS\n"
       ".TP\n.B 0\nsuccess\n.TP\n.B 64\nbad command line (EX_USAGE)\n.TP\n.B 65\nmalformed input file, named with the byte "
       "offset of the first problem (EX_DATAERR)\n.TP\n.B 66\nan input cannot be opened (EX_NOINPUT)\n.TP\n.B 70\ninternal "
       "error (EX_SOFTWARE)\n.TP\n.B 73\nan output cannot be created (EX_CANTCREAT)\n.TP\n.B 74\na read or write failed (EX_IOERR)\n";
  m << ".SH SEE ALSO\nThe README of mmm, and formats/SPEC.md for the files.\n";
  return m.str();
}

}  // namespace mmm
