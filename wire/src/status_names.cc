#include "densik/wire/status_names.h"

#include <absl/status/status.h>

namespace densik::wire {

std::string StatusCodeName(grpc::StatusCode code) {
  std::string name = absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
  return name.empty() ? "UNKNOWN" : name;
}

}  // namespace densik::wire
