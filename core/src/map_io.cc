#include "densik/map_io.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <span>
#include <sstream>
#include <string>
#include <vector>

namespace densik {

namespace {

std::string_view Trim(std::string_view s) {
  const auto not_space = [](char c) { return c != ' ' && c != '\t' && c != '\r' && c != '\n'; };
  while (!s.empty() && !not_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && !not_space(s.back())) s.remove_suffix(1);
  return s;
}

[[noreturn]] void Fail(const std::string& source, const std::string& what) {
  throw FormatError(source + ": " + what);
}

double ParseDouble(std::string_view text, const std::string& source, const std::string& key) {
  text = Trim(text);
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) {
    Fail(source, "'" + key + "' is not a finite number: '" + std::string(text) + "'");
  }
  return value;
}

}  // namespace

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path.string() + ": cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw FormatError(path.string() + ": read error");
  return buffer.str();
}

namespace {

// The numbers of one CSV row, one per key, in order.
std::vector<double> ParseRow(std::string_view row, const std::string& where,
                             std::span<const char* const> keys) {
  std::vector<double> values;
  for (size_t k = 0; k < keys.size(); ++k) {
    const size_t comma = row.find(',');
    const bool last = k + 1 == keys.size();
    if (last != (comma == std::string_view::npos)) {
      std::string expected;
      for (const char* key : keys) expected += std::string(expected.empty() ? "" : ",") + key;
      Fail(where, "expected " + expected);
    }
    values.push_back(ParseDouble(row.substr(0, comma), where, keys[k]));
    if (!last) row.remove_prefix(comma + 1);
  }
  return values;
}

// Calls `row` with the numbers of every non-empty line after the header.
template <typename RowFn>
void ForEachCsvRow(const std::filesystem::path& path, std::span<const char* const> keys,
                   RowFn row) {
  std::istringstream in(ReadFile(path));
  std::string line;
  if (!std::getline(in, line)) throw FormatError(path.string() + ": empty file, expected header");
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string_view text = Trim(line);
    if (text.empty()) continue;
    const std::string where = path.string() + " line " + std::to_string(line_number);
    row(ParseRow(text, where, keys), where);
  }
}

}  // namespace

std::vector<Pose2> LoadTargetsCsv(const std::filesystem::path& path) {
  static constexpr const char* kKeys[] = {"x", "y", "theta"};
  std::vector<Pose2> targets;
  ForEachCsvRow(path, kKeys, [&](const std::vector<double>& v, const std::string&) {
    targets.emplace_back(v[0], v[1], v[2]);
  });
  return targets;
}

std::vector<std::vector<Pose2>> LoadPathsCsv(const std::filesystem::path& path) {
  static constexpr const char* kKeys[] = {"path", "step", "x", "y", "theta"};
  std::vector<std::vector<Pose2>> paths;
  double current_path = 0.0;
  ForEachCsvRow(path, kKeys, [&](const std::vector<double>& v, const std::string& where) {
    if (v[0] != std::floor(v[0]) || v[1] != std::floor(v[1])) {
      Fail(where, "'path' and 'step' must be whole numbers");
    }
    if (paths.empty() || v[0] != current_path) {
      paths.emplace_back();
      current_path = v[0];
    }
    if (v[1] != static_cast<double>(paths.back().size())) {
      Fail(where, "'step' must count 0, 1, 2, ... within each path");
    }
    paths.back().emplace_back(v[2], v[3], v[4]);
  });
  return paths;
}

}  // namespace densik
