// The error of a description file that cannot be used: where it is wrong and which key.
#pragma once

#include <stdexcept>
#include <string>

namespace densik::io {

/// A place in a file: 1-based line and column, 0 when unknown (a file that cannot be opened).
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;
};

/// A file that cannot be read or does not follow its schema. what() reads
/// "FILE:LINE:COLUMN: KEY: MESSAGE" (without the parts that are unknown), KEY the path of the
/// offending key, e.g. "modules[2].angles[0]".
class FileError : public std::runtime_error {
 public:
  FileError(SourceLocation where, std::string key, const std::string& message);

  const SourceLocation& where() const { return where_; }
  const std::string& key() const { return key_; }

 private:
  SourceLocation where_;
  std::string key_;
};

}  // namespace densik::io
