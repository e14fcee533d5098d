#include "densik/map_io.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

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

std::vector<Pose2> LoadTargetsCsv(const std::filesystem::path& path) {
  std::istringstream in(ReadFile(path));
  std::string line;
  if (!std::getline(in, line)) throw FormatError(path.string() + ": empty file, expected header");
  std::vector<Pose2> targets;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string_view row = Trim(line);
    if (row.empty()) continue;
    const std::string where = path.string() + " line " + std::to_string(line_number);
    const size_t c1 = row.find(',');
    const size_t c2 = c1 == std::string_view::npos ? c1 : row.find(',', c1 + 1);
    if (c2 == std::string_view::npos || row.find(',', c2 + 1) != std::string_view::npos) {
      throw FormatError(where + ": expected x,y,theta");
    }
    const double x = ParseDouble(row.substr(0, c1), where, "x");
    const double y = ParseDouble(row.substr(c1 + 1, c2 - c1 - 1), where, "y");
    const double theta = ParseDouble(row.substr(c2 + 1), where, "theta");
    targets.emplace_back(x, y, theta);
  }
  return targets;
}

}  // namespace densik
