// Small file helpers of the dataset readers (internal).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/result.hpp"

namespace omnislam::dataset::detail {

Result<std::vector<std::uint8_t>> read_bytes(const std::string& path);
Result<std::string> read_text(const std::string& path);
Status write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes);

/// One data line of a CSV file ("#" lines and blank lines skipped), fields trimmed.
struct CsvLine {
  int line = 0;  ///< 1-based
  std::vector<std::string> fields;
};
Result<std::vector<CsvLine>> read_csv(const std::string& path);

/// Decimal int64; false when the text is not exactly one.
bool parse_int64(const std::string& s, std::int64_t& v);

}  // namespace omnislam::dataset::detail
