#pragma once
// What mmm-info reports about a file, as JSON: any mmm container (or stream of them), OctoMap
// trees, point clouds. Used by mmm-info and by tests that compare against golden output.
#include <nlohmann/json.hpp>
#include <string>

#include "core/bytes.hpp"

namespace mmm::info {

struct DescribeOptions {
  bool full = false;         // every record, not only counts
  double resolution = 0.1;   // voxel size used to describe point clouds as worlds
};

// Throws DataError (exit 65) for anything malformed, naming `name` and the byte offset.
nlohmann::json describeFile(ByteSpan bytes, const std::string& name, const DescribeOptions& options);

// The human-readable form of describeFile's JSON.
std::string formatText(const nlohmann::json& description);

}  // namespace mmm::info
