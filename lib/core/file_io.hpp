#pragma once
// Reading inputs and writing outputs the way every mmm tool does (DESIGN.md section 2):
// "-" is stdin or stdout, binary data never goes to a terminal, and outputs are written to a
// temporary file in the target folder and renamed into place, so a killed process never leaves a
// half-written file and `-o` may name an input.
#include <string>

#include "core/bytes.hpp"

namespace mmm {

// Whole file (or stdin for "-"). Throws Error(no_input) when it cannot be opened, Error(io) on a read error.
Bytes readInput(const std::string& path);

// True when the path is "-".
inline bool isStdio(const std::string& path) { return path == "-"; }

// Writes `data` to `path` atomically (or to stdout for "-"). `binary` refuses a terminal stdout.
// Throws Error(cant_create) when the temporary file cannot be made, Error(io) when writing fails.
void writeOutput(const std::string& path, ByteSpan data, bool binary = true);

// Lower-case extension of a path including the dot (".bt"), or "" when none.
std::string extensionOf(const std::string& path);

}  // namespace mmm
