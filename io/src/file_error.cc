#include "densik/io/file_error.h"

#include <sstream>
#include <utility>

namespace densik::io {
namespace {

std::string Describe(const SourceLocation& where, const std::string& key,
                     const std::string& message) {
  std::ostringstream out;
  out << where.file;
  if (where.line > 0) out << ':' << where.line;
  if (where.line > 0 && where.column > 0) out << ':' << where.column;
  out << ": ";
  if (!key.empty()) out << key << ": ";
  out << message;
  return out.str();
}

}  // namespace

FileError::FileError(SourceLocation where, std::string key, const std::string& message)
    : std::runtime_error(Describe(where, key, message)),
      where_(std::move(where)),
      key_(std::move(key)) {}

}  // namespace densik::io
