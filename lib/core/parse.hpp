#pragma once
// Parsing of the comma-separated numbers the tools take (`--pose x,y,z[,yaw]`, `--size 100x100x3`).
#include <string>
#include <vector>

namespace mmm {

// Splits `text` at `sep` and parses each piece as a finite double. Throws UsageError naming
// `option` when a piece is not a number, is NaN or infinite, or the count is not in [min_n, max_n].
std::vector<double> parseNumbers(const std::string& text, char sep, std::size_t min_n, std::size_t max_n,
                                 const std::string& option);

}  // namespace mmm
