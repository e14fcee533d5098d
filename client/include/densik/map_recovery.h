// The one map-recovery policy of every call that sends its map by id (Solve, SolveBatch,
// their asynchronous forms and SolveStream): when the server answers MAP_NOT_FOUND (the reason
// in the status details, never the message), upload the map once and retry by id; when the
// upload fails, or the retry meets MAP_NOT_FOUND again (another replica), send the grid inline.
#pragma once

#include <grpcpp/support/status.h>

#include "densik/wire/obstacle_map.h"

namespace densik {

class MapRecovery {
 public:
  /// What a call does next.
  enum class Step {
    kFinish,      ///< Hand the status to the caller.
    kUpload,      ///< Upload the map, then AfterUpload.
    kRetry,       ///< Send the request again as it is (by id).
    kSendInline,  ///< Put the grid into the request and send it again.
  };

  /// @param map the call's map; free space or an inline map never recovers.
  explicit MapRecovery(const wire::ObstacleMap& map);

  /// The step after an attempt that ended with `status`.
  Step AfterAttempt(const grpc::Status& status);
  /// The step after the upload that AfterAttempt asked for: kRetry, or kSendInline when it failed.
  Step AfterUpload(const grpc::Status& upload);
  /// Whether the map was uploaded or sent inline (the results' map_uploaded).
  bool engaged() const { return stage_ != Stage::kById; }

 private:
  enum class Stage { kById, kUploaded, kInline };
  bool by_id_;
  Stage stage_ = Stage::kById;
};

}  // namespace densik
