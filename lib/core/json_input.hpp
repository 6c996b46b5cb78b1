#pragma once
// JSON inputs (robots.json, instance.json, run.json): every way nlohmann_json can refuse a text or a
// value becomes DataError (exit 65) naming the file, never another exception.
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace mmm {

// Parses `text`, read from `file`. Throws DataError with the byte of a syntax error, or naming the
// number that does not fit (nlohmann's out_of_range), or any other refusal of the parser.
nlohmann::json parseJson(std::string_view text, const std::string& file);

// Runs `interpret` over parsed JSON and returns what it returns. A nlohmann exception escaping it (a
// value of a type a check did not foresee) is malformed input too: DataError naming `file`.
template <class F>
auto interpretJson(const std::string& file, F&& interpret) -> decltype(interpret()) {
  try {
    return interpret();
  } catch (const nlohmann::json::exception& e) {
    throw DataError(file, std::string("unexpected JSON value: ") + e.what());
  }
}

}  // namespace mmm
