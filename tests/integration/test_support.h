// Shared helpers of the integration tests: an in-process densik-server on an ephemeral port,
// stubs, benchmark data, and independent checks of responses (forward kinematics by angle
// accumulation, eq. 15 by hand) that do not go through the server's code.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "densik/collision.h"
#include "densik/density.h"
#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/map_io.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/v1/inverse_kinematics.grpc.pb.h"
#include "densik/wire/enums.h"
#include "densik/wire/geometry.h"
#include "densik/wire/request_validation.h"
#include "densik/wire/response.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "server.h"

namespace densik::test {

namespace v1 = ::densik::v1;

inline const std::filesystem::path kBenchDir = DENSIK_BENCH_DATA_DIR;

/// A test configuration: ephemeral ports on 127.0.0.1, two worker threads, no cache.
inline server::ServerConfig TestConfig() {
  server::ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.metrics_listen = "127.0.0.1:0";
  config.threads = 2;
  // The paper's greedy pass, so that answers compare with the core Solver exactly; the search
  // presets have tests of their own (search_service_test.cc).
  config.limits.default_preset = SearchPreset::kFast;
  return config;
}

/// Starts a server and waits until its densities are resident.
inline std::unique_ptr<server::Server> StartServer(server::ServerConfig config = TestConfig()) {
  auto s = std::make_unique<server::Server>(std::move(config));
  s->Start();
  s->LoadDensities();
  return s;
}

inline std::shared_ptr<grpc::Channel> Connect(int port) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  args.SetMaxSendMessageSize(256 << 20);
  // Reconnect quickly to a server that is not listening yet (the default backoff is 1 s+).
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 20);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 100);
  // gRPC's MIN_CONNECT_TIMEOUT, the time one connection attempt may take, not a backoff (as
  // ClientOptions::connect_timeout says): at 20 ms, connections to a server busy with a batch
  // under TSan were abandoned ("tcp handshaker shutdown") and calls failed at once. A refused
  // connection fails at once whatever this is.
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 10000);
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                   grpc::InsecureChannelCredentials(), args);
}

/// A client context with a deadline, so that no test call can hang.
inline std::unique_ptr<grpc::ClientContext> Context(double seconds = 30.0) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
  return context;
}

inline OccupancyGrid BenchMap(int index) {
  return io::LoadMapServerMap(kBenchDir / ("map_" + std::to_string(1000 + index) + ".yaml"));
}

inline std::vector<Pose2> BenchTargets() { return LoadTargetsCsv(kBenchDir / "targets.csv"); }

using wire::ToWire;  // poses and grids as messages

/// The in-process reference: paper-17 and its densities built by the core directly.
struct Reference {
  Manipulator arm = MakePaperManipulator(17);
  SectionDensities densities = SectionDensities::Build(arm);
  Solver solver{arm, densities};
};

inline double WrapDifference(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

/// Checks a response of paper-17 without the server's code: frames and end effector by
/// accumulating joint angles (s - 2) * 18 degrees and unit steps along them, the error by
/// eq. 15 (L^2 = 0.1, wrapped dtheta), the collision verdict against core's
/// FirstCollidingModule, convergence and outcome from those.
inline void ExpectConsistent(const v1::SolveResponse& r, const Pose2& target,
                             const OccupancyGrid* grid, double tolerance = 0.2,
                             double reach = 17.0) {
  ASSERT_EQ(r.states_size(), 17);
  ASSERT_EQ(r.frames_size(), 3 * 17);
  double x = 0.0, y = 0.0, theta = 0.0;
  for (int k = 0; k < 17; ++k) {
    ASSERT_GE(r.states(k), 0);
    ASSERT_LT(r.states(k), 5);
    theta += (r.states(k) - 2) * 18.0 * std::numbers::pi / 180.0;
    x += std::cos(theta);
    y += std::sin(theta);
    EXPECT_NEAR(r.frames(3 * k), x, 1e-9) << "frame " << k;
    EXPECT_NEAR(r.frames(3 * k + 1), y, 1e-9) << "frame " << k;
    EXPECT_NEAR(WrapDifference(r.frames(3 * k + 2) - theta), 0.0, 1e-9) << "frame " << k;
  }
  EXPECT_NEAR(r.end_effector().x(), x, 1e-9);
  EXPECT_NEAR(r.end_effector().y(), y, 1e-9);
  EXPECT_NEAR(WrapDifference(r.end_effector().theta() - theta), 0.0, 1e-9);
  const double dx = x - target.x();
  const double dy = y - target.y();
  const double dtheta = WrapDifference(theta - target.theta());
  const double error = std::sqrt(dx * dx + dy * dy + 0.1 * dtheta * dtheta);
  EXPECT_NEAR(r.error(), error, 1e-9);

  const std::vector<int> states(r.states().begin(), r.states().end());
  const int colliding =
      grid != nullptr ? FirstCollidingModule(*grid, MakePaperManipulator(17), states) : -1;
  EXPECT_EQ(r.first_colliding_module(), colliding);
  EXPECT_EQ(r.collision_free(), colliding < 0);
  EXPECT_EQ(r.converged(), colliding < 0 && r.error() <= tolerance);
  // Out of reach by distance, or proved unreachable by the search (checked by the tests of
  // the verdicts themselves).
  const bool unreachable = std::hypot(target.x(), target.y()) > reach + tolerance ||
                           r.verdict() == v1::VERDICT_UNREACHABLE;
  const v1::Outcome expected = unreachable      ? v1::OUTCOME_UNREACHABLE
                               : r.converged()  ? v1::OUTCOME_CONVERGED
                               : colliding >= 0 ? v1::OUTCOME_COLLISION
                                                : v1::OUTCOME_NOT_CONVERGED;
  EXPECT_EQ(r.outcome(), expected);
  EXPECT_GE(r.solve_time_us(), 0.0);
}

/// Joint positions of paper-17 (base at the origin, then every distal origin).
inline std::vector<Eigen::Vector2d> PaperJointPoints(const std::vector<int>& states) {
  std::vector<Eigen::Vector2d> points{Eigen::Vector2d::Zero()};
  double theta = 0.0;
  for (int s : states) {
    theta += (s - 2) * 18.0 * std::numbers::pi / 180.0;
    points.push_back(points.back() + Eigen::Vector2d(std::cos(theta), std::sin(theta)));
  }
  return points;
}

inline bool PaperChainCollides(const OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& p) {
  for (size_t k = 0; k + 1 < p.size(); ++k) {
    if (SegmentCollides(grid, p[k], p[k + 1])) return true;
  }
  return false;
}

/// Checks a TRANSITION_SAFE answer of paper-17 without the planner's code: the switches take
/// `present` to the answer's states, each switching a differing module once; every
/// configuration on the way is collision-free, and so is every motion: the rest of the chain
/// turned about the switching joint, sampled so that no point moves more than an eighth of a
/// cell between samples, each segment tested with the exact segment-versus-cell test.
inline void ExpectSafeTransition(const std::vector<int>& present, const v1::SolveResponse& r,
                                 const OccupancyGrid& grid) {
  ASSERT_EQ(r.transition_status(), v1::TRANSITION_SAFE);
  std::vector<int> config = present;
  std::vector<bool> switched(present.size(), false);
  ASSERT_FALSE(PaperChainCollides(grid, PaperJointPoints(config)));
  for (const v1::Switch& s : r.transition()) {
    ASSERT_GE(s.module(), 0);
    ASSERT_LT(s.module(), static_cast<int>(config.size()));
    const size_t m = static_cast<size_t>(s.module());
    ASSERT_FALSE(switched[m]) << "module " << m << " switched twice";
    switched[m] = true;
    ASSERT_EQ(config[m], s.from_state());
    const std::vector<Eigen::Vector2d> joints = PaperJointPoints(config);
    const double turn = (s.to_state() - s.from_state()) * 18.0 * std::numbers::pi / 180.0;
    double radius = 0.0;
    for (size_t k = m; k < joints.size(); ++k) {
      radius = std::max(radius, (joints[k] - joints[m]).norm());
    }
    const int intervals =
        static_cast<int>(std::ceil(radius * std::abs(turn) / (grid.resolution() / 8.0)));
    for (int i = 1; i < intervals; ++i) {
      const double a = turn * i / intervals;
      std::vector<Eigen::Vector2d> moved = joints;
      for (size_t k = m + 1; k < joints.size(); ++k) {
        const Eigen::Vector2d d = joints[k] - joints[m];
        moved[k] = joints[m] + Eigen::Vector2d(std::cos(a) * d.x() - std::sin(a) * d.y(),
                                               std::sin(a) * d.x() + std::cos(a) * d.y());
      }
      ASSERT_FALSE(PaperChainCollides(grid, moved)) << "module " << m << " at " << a << " rad";
    }
    config[m] = s.to_state();
    ASSERT_FALSE(PaperChainCollides(grid, PaperJointPoints(config))) << "after module " << m;
  }
  EXPECT_EQ(config, std::vector<int>(r.states().begin(), r.states().end()));
}

/// Whether a response equals an in-process solution exactly (every state and every double).
inline void ExpectSameAsCore(const v1::SolveResponse& r, const Solution& s) {
  ASSERT_EQ(r.states_size(), static_cast<int>(s.states.size()));
  for (size_t k = 0; k < s.states.size(); ++k) {
    ASSERT_EQ(r.states(static_cast<int>(k)), s.states[k]) << "module " << k;
  }
  ASSERT_EQ(r.frames_size(), 3 * static_cast<int>(s.frames.size()));
  for (size_t k = 0; k < s.frames.size(); ++k) {
    const int i = 3 * static_cast<int>(k);
    ASSERT_EQ(r.frames(i), s.frames[k].x()) << "frame " << k;
    ASSERT_EQ(r.frames(i + 1), s.frames[k].y()) << "frame " << k;
    ASSERT_EQ(r.frames(i + 2), s.frames[k].theta()) << "frame " << k;
  }
  ASSERT_EQ(r.end_effector().x(), s.end_effector.x());
  ASSERT_EQ(r.end_effector().y(), s.end_effector.y());
  ASSERT_EQ(r.end_effector().theta(), s.end_effector.theta());
  ASSERT_EQ(r.error(), s.error);
  ASSERT_EQ(r.collision_free(), s.collision_free);
  ASSERT_EQ(r.first_colliding_module(), s.first_colliding_module);
  ASSERT_EQ(r.converged(), s.converged);
}

/// Whether two responses are the same answer (solve times aside).
inline bool SameAnswer(const v1::SolveResponse& a, const v1::SolveResponse& b) {
  v1::SolveResponse x = a, y = b;
  x.clear_solve_time_us();
  y.clear_solve_time_us();
  return x.SerializeAsString() == y.SerializeAsString();
}

/// grpc.health.v1.Health/Check of a service ("" = the server).
inline grpc::health::v1::HealthCheckResponse::ServingStatus HealthStatus(
    grpc::health::v1::Health::Stub& stub, const std::string& service, grpc::Status* status,
    double deadline_s = 5.0) {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  *status = stub.Check(Context(deadline_s).get(), request, &response);
  return response.status();
}

}  // namespace densik::test
