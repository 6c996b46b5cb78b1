#include "core/json_input.hpp"

namespace mmm {

nlohmann::json parseJson(std::string_view text, const std::string& file) {
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw DataError(file, e.byte > 0 ? e.byte - 1 : 0, std::string("not valid JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw DataError(file, std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace mmm
