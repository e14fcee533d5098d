#include "densik/map_recovery.h"

#include "densik/wire/error_reason.h"

namespace densik {

MapRecovery::MapRecovery(const wire::ObstacleMap& map)
    : by_id_(!map.free_space() && map.transfer() == wire::MapTransfer::kById) {}

MapRecovery::Step MapRecovery::AfterAttempt(const grpc::Status& status) {
  if (!by_id_ || status.ok() || wire::ReasonOf(status) != wire::ErrorReason::kMapNotFound) {
    return Step::kFinish;
  }
  switch (stage_) {
    case Stage::kById:
      stage_ = Stage::kUploaded;
      return Step::kUpload;
    case Stage::kUploaded:
      stage_ = Stage::kInline;
      return Step::kSendInline;
    case Stage::kInline:
      break;
  }
  return Step::kFinish;
}

MapRecovery::Step MapRecovery::AfterUpload(const grpc::Status& upload) {
  if (upload.ok()) return Step::kRetry;
  stage_ = Stage::kInline;
  return Step::kSendInline;
}

}  // namespace densik
