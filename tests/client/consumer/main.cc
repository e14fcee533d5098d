// Uses the installed package: a core solve-free computation and a client over a channel that
// is never connected (no server is needed to build requests or digests).
#include <densik/client.h>
#include <densik/manipulator.h>
#include <densik/map_digest.h>

#include <cstdio>

int main() {
  const densik::Manipulator arm = densik::MakePaperManipulator(17);
  const std::vector<int> states(17, 2);
  const densik::Pose2 end = arm.EndEffector(states);
  densik::OccupancyGrid grid({0.0, 0.0}, 0.1, 4, 4, std::vector<uint8_t>(16, 0));
  const std::string id = densik::GridDigestHex(grid);
  densik::Client client("127.0.0.1:1");
  const densik::v1::SolveRequest request =
      densik::MakeSolveRequest(end, densik::ObstacleMap(grid), densik::SolveSettings{});
  std::printf("end (%.1f, %.1f), map %s\n", end.x(), end.y(), id.c_str());
  return end.x() > 16.9 && id.size() == 64 && request.map_id() == id ? 0 : 1;
}
