// The content digest of an occupancy grid, computed exactly as densik-server computes a map_id,
// so that the client can name a map by id before (or without) uploading it. Kept for callers
// of densik::GridDigestHex; the digest itself lives in densik/wire/digest.h.
#pragma once

#include "densik/wire/digest.h"

namespace densik {

using wire::GridDigestHex;

}  // namespace densik
