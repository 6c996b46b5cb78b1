#pragma once
// Parsing of the comma-separated numbers the tools take (`--pose x,y,z[,yaw]`, `--size 100x100x3`).
#include <functional>
#include <string>
#include <vector>

namespace mmm {

// Splits `text` at `sep` and parses each piece as a finite double. Throws UsageError naming
// `option` when a piece is not a number, is NaN or infinite, or the count is not in [min_n, max_n].
std::vector<double> parseNumbers(const std::string& text, char sep, std::size_t min_n, std::size_t max_n,
                                 const std::string& option);

// The text files of one record a line (mmm-star --poses, mmm-plan lonely --blocked): calls
// `row(line, at)` for each line of `text` that is neither blank nor a '#' comment, the line without
// its surrounding blanks (spaces, tabs, a CR), `at` naming it ("NAME: line N"). A UsageError that
// `row` throws (parseNumbers') becomes a DataError at that line.
void forEachDataLine(const std::string& text, const std::string& name,
                     const std::function<void(const std::string& line, const std::string& at)>& row);

}  // namespace mmm
