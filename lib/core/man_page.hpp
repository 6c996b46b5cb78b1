#pragma once
// A tool's man page, made from the same CLI11 option definitions as its --help (issue 10): so the
// page, --help and the README's help blocks (scripts/update-readme-help.sh) cannot drift apart.
#include <CLI/CLI.hpp>
#include <string>

namespace mmm {

// `app` (a tool's parser, subcommands included) as a roff man page of section 1: NAME (from the
// description's first sentence), SYNOPSIS, DESCRIPTION, OPTIONS (each with its type, default and
// whether it is required), a section per subcommand, EXIT STATUS (the sysexits codes of
// core/error.hpp) and SEE ALSO. `version` goes in the page's header.
std::string manPage(const CLI::App& app, const std::string& version);

}  // namespace mmm
