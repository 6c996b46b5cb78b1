#include "core/parse.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "core/error.hpp"

namespace mmm {

std::vector<double> parseNumbers(const std::string& text, char sep, std::size_t min_n, std::size_t max_n,
                                 const std::string& option) {
  std::vector<double> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = text.find(sep, start);
    const std::string piece = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    char* stop = nullptr;
    errno = 0;
    const double v = std::strtod(piece.c_str(), &stop);
    if (piece.empty() || stop != piece.c_str() + piece.size() || errno == ERANGE)
      throw UsageError(option + ": '" + piece + "' is not a number (in '" + text + "')");
    if (!std::isfinite(v)) throw UsageError(option + ": '" + piece + "' is not a finite number");
    out.push_back(v);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  if (out.size() < min_n || out.size() > max_n) {
    const std::string want = min_n == max_n ? std::to_string(min_n)
                                            : std::to_string(min_n) + " to " + std::to_string(max_n);
    throw UsageError(option + ": expected " + want + " numbers separated by '" + std::string(1, sep) + "', got '" +
                     text + "'");
  }
  return out;
}

void forEachDataLine(const std::string& text, const std::string& name,
                     const std::function<void(const std::string& line, const std::string& at)>& row) {
  std::size_t line_no = 0, start = 0;
  while (start < text.size()) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string at = name + ": line " + std::to_string(line_no);
    try {
      row(line.substr(first, line.find_last_not_of(" \t\r") - first + 1), at);
    } catch (const UsageError& e) {
      throw DataError(at, e.what());
    }
  }
}

}  // namespace mmm
