// densik::Client against in-process servers: every call, deadlines, the NOT_FOUND-then-upload
// path, retries across a server restart, round_robin over two servers, asynchronous calls and
// sessions. Solutions are checked independently: the forward kinematics of the returned states,
// accumulated here with plain cos/sin, must give the returned frames and end pose.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <future>
#include <thread>

#include "../common/tcp_sockets.h"
#include "densik/client.h"
#include "densik/io/map_file.h"
#include "grid_source.h"
#include "test_server.h"

namespace densik {
namespace {

using namespace std::chrono_literals;
using testing::TestServer;

constexpr double kPi = 3.14159265358979323846;
constexpr double kStepRadians = 18.0 * kPi / 180.0;  // paper-17: states {-36,-18,0,18,36} deg

double Wrap(double a) { return a - 2 * kPi * std::floor((a + kPi) / (2 * kPi)); }

// Checks a paper-17 answer against its target without the library's kinematics.
void ExpectConsistent(const SolveResult& r, const Pose2& target, double tolerance = 0.2) {
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  const Solution& s = r.solution;
  ASSERT_EQ(s.states.size(), 17u);
  ASSERT_EQ(s.frames.size(), 17u);
  double x = 0, y = 0, theta = 0;
  for (size_t i = 0; i < s.states.size(); ++i) {
    ASSERT_GE(s.states[i], 0);
    ASSERT_LE(s.states[i], 4);
    theta += (s.states[i] - 2) * kStepRadians;
    x += std::cos(theta);
    y += std::sin(theta);
    EXPECT_NEAR(s.frames[i].x(), x, 1e-9);
    EXPECT_NEAR(s.frames[i].y(), y, 1e-9);
    EXPECT_NEAR(Wrap(s.frames[i].theta() - theta), 0.0, 1e-9);
  }
  EXPECT_NEAR(s.end_effector.x(), x, 1e-9);
  EXPECT_NEAR(s.end_effector.y(), y, 1e-9);
  const double dtheta = Wrap(theta - target.theta());
  const double error = std::sqrt((x - target.x()) * (x - target.x()) +
                                 (y - target.y()) * (y - target.y()) + 0.1 * dtheta * dtheta);
  EXPECT_NEAR(s.error, error, 1e-9);
  EXPECT_EQ(s.converged, s.collision_free && s.error <= tolerance);
  if (s.converged) {
    EXPECT_EQ(r.outcome, v1::OUTCOME_CONVERGED);
  } else {
    EXPECT_NE(r.outcome, v1::OUTCOME_CONVERGED);
  }
  EXPECT_EQ(s.collision_free, s.first_colliding_module < 0);
  EXPECT_GT(s.solve_time.count(), 0);
}

const Pose2 kTarget(10.0, 3.0, 0.5);

ObstacleMap BenchMap() {
  return ObstacleMap(
      io::LoadMapServerMap(std::string(DENSIK_TEST_DATA_DIR) + "/bench/map_1000.yaml"));
}

class ClientTest : public ::testing::Test {
 protected:
  TestServer server_;
  Client client_{server_.address()};
};

TEST_F(ClientTest, PingAndHealth) {
  EXPECT_TRUE(client_.Ping().ok());
  const HealthResult health = client_.Health();
  ASSERT_TRUE(health.ok()) << health.status.error_message();
  EXPECT_TRUE(health.serving);
  EXPECT_EQ(health.state, "SERVING");
  EXPECT_TRUE(client_.WaitUntilServing(std::chrono::system_clock::now() + 2s));
  EXPECT_EQ(client_.Health("no.such.Service").status.error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ClientTest, Manipulators) {
  const ManipulatorResult m = client_.GetManipulator();
  ASSERT_TRUE(m.ok()) << m.status.error_message();
  EXPECT_EQ(m.manipulator.name(), "paper-17");
  ASSERT_EQ(m.manipulator.modules_size(), 17);
  ASSERT_EQ(m.manipulator.modules(0).states_size(), 5);
  EXPECT_NEAR(m.manipulator.modules(0).states(0).transform().theta(), -2 * kStepRadians, 1e-12);
  EXPECT_NEAR(m.manipulator.reach(), 17.0, 1e-9);
  EXPECT_EQ(client_.GetManipulator("paper-99").status.error_code(), grpc::StatusCode::NOT_FOUND);
  const ManipulatorListResult list = client_.ListManipulators();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list.manipulators.size(), 1u);
  EXPECT_TRUE(list.manipulators[0].is_default());
}

TEST_F(ClientTest, SolveInFreeSpace) {
  const SolveResult r = client_.Solve(kTarget);
  ExpectConsistent(r, kTarget);
  EXPECT_TRUE(r.solution.collision_free);
  EXPECT_FALSE(r.map_uploaded);
  // The proto form gives the same answer.
  const SolveResult raw = client_.Solve(MakeSolveRequest(kTarget, {}, {}));
  ASSERT_TRUE(raw.ok());
  EXPECT_EQ(raw.solution.states, r.solution.states);
}

TEST_F(ClientTest, UnreachableTargetIsBestEffort) {
  const Pose2 far(40.0, 0.0, 0.0);
  const SolveResult r = client_.Solve(far);
  ExpectConsistent(r, far);
  EXPECT_EQ(r.outcome, v1::OUTCOME_UNREACHABLE);
}

TEST_F(ClientTest, MapByIdIsUploadedOnNotFoundThenUsedById) {
  const ObstacleMap map = BenchMap();
  ASSERT_EQ(server_.maps(), 0u);
  const SolveResult first = client_.Solve(kTarget, map);
  ExpectConsistent(first, kTarget);
  EXPECT_TRUE(first.map_uploaded);
  EXPECT_EQ(server_.maps(), 1u);
  const SolveResult second = client_.Solve(kTarget, map);
  ExpectConsistent(second, kTarget);
  EXPECT_FALSE(second.map_uploaded);
  EXPECT_EQ(second.solution.states, first.solution.states);
  // The inline grid gives the identical answer.
  const SolveResult inline_grid = client_.Solve(kTarget, map.WithTransfer(MapTransfer::kInline));
  ASSERT_TRUE(inline_grid.ok());
  EXPECT_EQ(inline_grid.solution.states, first.solution.states);
  EXPECT_EQ(inline_grid.solution.collision_free, first.solution.collision_free);
}

// A path by map id: uploaded once on NOT_FOUND; every waypoint's answer consistent, its
// switches recounted from the arm's configuration before it, and the planned transitions
// take that configuration to the answer.
TEST_F(ClientTest, SolvePathRecoversTheMapAndCountsSwitchesFromStepToStep) {
  const ObstacleMap map = BenchMap();
  std::vector<Pose2> path;
  for (int k = 0; k < 12; ++k) path.emplace_back(10.0 + 0.1 * k, 3.0 + 0.05 * k, 0.5);
  SolveSettings settings;
  settings.preset = v1::SEARCH_PRESET_BALANCED;
  // The arm starts at the answer for the first waypoint (by inline grid: the map stays unsent).
  const SolveResult start =
      client_.Solve(path[0], map.WithTransfer(MapTransfer::kInline), settings);
  ASSERT_TRUE(start.solution.converged);
  settings.current_states = start.solution.states;
  settings.plan_transition = true;
  const PathAnswer answer = client_.SolvePath(path, map, settings, 3);
  ASSERT_TRUE(answer.ok()) << answer.status.error_message();
  EXPECT_TRUE(answer.map_uploaded);
  ASSERT_EQ(answer.waypoints.size(), path.size());
  std::vector<int> arm = settings.current_states;
  int total = 0, moved = 0;
  for (size_t k = 0; k < path.size(); ++k) {
    const SolveResult& w = answer.waypoints[k];
    ExpectConsistent(w, path[k]);
    int switches = 0;
    for (size_t m = 0; m < arm.size(); ++m) switches += arm[m] != w.solution.states[m];
    ASSERT_TRUE(w.switches.has_value());
    EXPECT_EQ(*w.switches, switches);
    if (!w.solution.converged || w.transition_status != v1::TRANSITION_SAFE) continue;
    std::vector<int> config = arm;
    for (const Switch& s : w.transition) config[static_cast<size_t>(s.module)] = s.to_state;
    EXPECT_EQ(config, w.solution.states);
    ++moved;
    total += switches;
    arm = w.solution.states;
  }
  EXPECT_EQ(answer.converged_waypoints, moved);
  EXPECT_EQ(answer.total_switches, total);
  EXPECT_GT(moved, 6);
  // Without a start the server refuses the path, naming the field.
  settings.current_states.clear();
  const PathAnswer refused = client_.SolvePath(path, map, settings);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(refused.status.error_message().find("current_states"), std::string::npos);
}

// Next to the controller: the server on a Unix domain socket, dialled as unix:PATH, answers as
// it does over TCP.
TEST(UnixSocketTest, AServerOnAUnixSocketAnswersAsOverTcp) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("densik-client-" + std::to_string(::getpid()) + ".sock"))
                               .string();
  const ObstacleMap map = BenchMap();
  std::vector<int> over_unix;
  {
    TestServer unix_server("unix:" + path);
    EXPECT_TRUE(std::filesystem::exists(path));
    Client client(unix_server.address());
    EXPECT_TRUE(client.Ping().ok());
    const SolveResult r = client.Solve(kTarget, map);
    ExpectConsistent(r, kTarget);
    EXPECT_TRUE(r.map_uploaded);
    over_unix = r.solution.states;
  }
  TestServer tcp_server;
  const SolveResult over_tcp = Client(tcp_server.address()).Solve(kTarget, map);
  ASSERT_TRUE(over_tcp.ok());
  EXPECT_EQ(over_tcp.solution.states, over_unix);
}

TEST_F(ClientTest, PutObstacleMapReturnsTheLocalDigest) {
  const ObstacleMap map = BenchMap();
  const PutMapResult put = client_.PutObstacleMap(map);
  ASSERT_TRUE(put.ok()) << put.status.error_message();
  EXPECT_EQ(put.map_id, map.id());
  EXPECT_FALSE(put.already_present);
  EXPECT_GT(put.bytes, 0u);
  EXPECT_TRUE(client_.PutObstacleMap(map).already_present);
  EXPECT_EQ(client_.PutObstacleMap(ObstacleMap()).status.error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(ClientTest, UnknownManipulatorIsNotFoundWithoutUpload) {
  SolveSettings settings;
  settings.manipulator = "paper-99";
  const SolveResult r = client_.Solve(kTarget, BenchMap(), settings);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_FALSE(r.map_uploaded);
}

TEST_F(ClientTest, InvalidArgumentNamesTheField) {
  SolveSettings settings;
  settings.tolerance = -1;
  const SolveResult r = client_.Solve(kTarget, {}, settings);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(r.status.error_message().find("tolerance"), std::string::npos);
}

TEST_F(ClientTest, SolveBatchEqualsOneSolvePerTarget) {
  const ObstacleMap map(tools::CircleFieldGrid(10, 1001));
  std::vector<Pose2> targets;
  for (int k = 0; k < 40; ++k) targets.emplace_back(2.0 + 0.35 * k, -2.0 + 0.3 * k, 0.1 * k);
  const BatchResult batch = client_.SolveBatch(targets, map);
  ASSERT_TRUE(batch.ok()) << batch.status.error_message();
  EXPECT_TRUE(batch.map_uploaded);
  ASSERT_EQ(batch.results.size(), targets.size());
  EXPECT_GT(batch.server_wall_time_us, 0);
  for (size_t k = 0; k < targets.size(); ++k) {
    ExpectConsistent(batch.results[k], targets[k]);
    const SolveResult one = client_.Solve(targets[k], map);
    ASSERT_TRUE(one.ok());
    EXPECT_EQ(one.solution.states, batch.results[k].solution.states) << k;
  }
}

TEST_F(ClientTest, DeadlinesAreHonoured) {
  const auto past = std::chrono::system_clock::now() - 1ms;
  EXPECT_EQ(client_.Ping(past).error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_EQ(client_.Solve(kTarget, {}, {}, past).status.error_code(),
            grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_EQ(client_.PingFuture(past).get().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  // A default deadline applies when none is given.
  ClientOptions options;
  options.timeout = 1ms;
  Client hasty(server_.address(), options);
  std::vector<Pose2> many(5000, kTarget);
  EXPECT_EQ(hasty.SolveBatch(many).status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
}

TEST_F(ClientTest, AsyncCallsMatchSyncCalls) {
  const ObstacleMap map = BenchMap();
  std::vector<Pose2> targets;
  for (int k = 0; k < 16; ++k) targets.emplace_back(3.0 + 0.7 * k, 1.0 + 0.4 * k, -1.0 + 0.15 * k);
  std::vector<std::future<SolveResult>> futures;
  for (const Pose2& t : targets) futures.push_back(client_.SolveFuture(t, map));
  int uploads = 0;
  for (size_t k = 0; k < targets.size(); ++k) {
    const SolveResult r = futures[k].get();
    ExpectConsistent(r, targets[k]);
    uploads += r.map_uploaded;
    EXPECT_EQ(client_.Solve(targets[k], map).solution.states, r.solution.states);
  }
  EXPECT_GE(uploads, 1);  // concurrent first calls may each upload once
  EXPECT_EQ(server_.maps(), 1u);

  std::promise<grpc::Status> pinged;
  client_.PingAsync([&](grpc::Status s) { pinged.set_value(std::move(s)); });
  EXPECT_TRUE(pinged.get_future().get().ok());

  const BatchResult batch = client_.SolveBatchFuture(targets, map).get();
  ASSERT_TRUE(batch.ok());
  ASSERT_EQ(batch.results.size(), targets.size());
  EXPECT_EQ(batch.results[3].solution.states, client_.Solve(targets[3], map).solution.states);

  // A callback that fails: NOT_FOUND for the manipulator, reported through the callback.
  SolveSettings unknown;
  unknown.manipulator = "paper-99";
  EXPECT_EQ(client_.SolveFuture(kTarget, map, unknown).get().status.error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST_F(ClientTest, SessionAnswersInOrderAndRecoversTheMap) {
  const ObstacleMap map(tools::CircleFieldGrid(12, 1002));
  std::vector<Pose2> targets;
  for (int k = 0; k < 12; ++k) targets.emplace_back(4.0 + 0.5 * k, 6.0 - 0.4 * k, 0.2 * k);
  auto session = client_.OpenSession(map);
  // The first answer needs the map: the stream ends NOT_FOUND, the session uploads and resends.
  const SolveResult first = session->Solve(targets[0]);
  ExpectConsistent(first, targets[0]);
  EXPECT_TRUE(first.map_uploaded);
  EXPECT_EQ(server_.maps(), 1u);
  // Pipelined: all sent, then all received, in order.
  for (size_t k = 1; k < targets.size(); ++k) ASSERT_TRUE(session->Send(targets[k]));
  EXPECT_EQ(session->outstanding(), targets.size() - 1);
  for (size_t k = 1; k < targets.size(); ++k) {
    const SolveResult r = session->Receive();
    ExpectConsistent(r, targets[k]);
    EXPECT_EQ(r.solution.states, client_.Solve(targets[k], map).solution.states) << k;
  }
  EXPECT_EQ(session->Receive().status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_TRUE(session->Close().ok());
}

// A request the caller built goes out with the session's map (uploaded when missing), and its
// follow makes the stream count the next answer's switches from the last converged one.
TEST_F(ClientTest, SessionSendsTheCallersRequestsWithItsMap) {
  const ObstacleMap map(tools::CircleFieldGrid(12, 1002));
  auto session = client_.OpenSession(map);
  const Pose2 a(4.0, 6.0, 0.0), b(4.1, 6.0, 0.0);
  v1::SolveRequest request = MakeSolveRequest(a, ObstacleMap{}, SolveSettings{});
  request.set_follow(true);
  const SolveResult first = session->Solve(request);
  ExpectConsistent(first, a);
  EXPECT_TRUE(first.map_uploaded);
  EXPECT_EQ(first.solution.states, client_.Solve(a, map).solution.states);
  EXPECT_FALSE(first.switches.has_value());
  ASSERT_TRUE(first.solution.converged);
  request = MakeSolveRequest(b, ObstacleMap{}, SolveSettings{});
  request.mutable_options()->set_objective(v1::OBJECTIVE_FEWEST_SWITCHES);
  const SolveResult second = session->Solve(request);
  ExpectConsistent(second, b);
  ASSERT_TRUE(second.switches.has_value());
  int differ = 0;
  for (size_t i = 0; i < second.solution.states.size(); ++i) {
    differ += second.solution.states[i] != first.solution.states[i];
  }
  EXPECT_EQ(*second.switches, differ);
  EXPECT_TRUE(session->Close().ok());
}

TEST_F(ClientTest, SessionEndsWithTheFirstInvalidRequest) {
  SolveSettings bad;
  bad.tolerance = -1;
  auto session = client_.OpenSession({}, bad);
  EXPECT_EQ(session->Solve(kTarget).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(session->Close().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST(ClientRetry, CallSucceedsAcrossAServerRestartOnTheSamePort) {
  auto server = std::make_unique<TestServer>();
  const int port = server->port();
  ClientOptions options;
  // Wide backoff so that the retry window (sum of the jittered backoffs) covers a restart.
  options.retry.initial_backoff = 500ms;
  options.retry.max_backoff = 4s;
  Client client("127.0.0.1:" + std::to_string(port), options);
  ASSERT_TRUE(client.Ping().ok());

  server.reset();  // down: calls now fail UNAVAILABLE and are retried
  std::thread restart([&] {
    std::this_thread::sleep_for(300ms);
    server = std::make_unique<TestServer>(port);
  });
  const auto start = std::chrono::steady_clock::now();
  const SolveResult r = client.Solve(kTarget, {}, {}, std::chrono::system_clock::now() + 20s);
  const auto waited = std::chrono::steady_clock::now() - start;
  restart.join();
  ExpectConsistent(r, kTarget);
  EXPECT_GE(waited, 250ms) << "answered before the server was back: no retry happened";
}

// Destroying a Client waits for the asynchronous calls it started: every callback has run when
// the destructor returns, including that of a call waiting on its retry alarm (whose retry uses
// the client's stub), so no call's state outlives the channel.
TEST(ClientLifetime, DestructionWaitsForTheAsynchronousCalls) {
  TestServer server;
  std::atomic<int> finished{0};
  constexpr int kEach = 24;
  {
    Client client(server.address());
    const std::vector<Pose2> targets(50, kTarget);
    for (int k = 0; k < kEach; ++k) {
      client.PingAsync([&](grpc::Status) { finished.fetch_add(1); });
      client.SolveAsync(kTarget, {}, {}, [&](SolveResult) { finished.fetch_add(1); });
      client.SolveBatchAsync(targets, {}, {}, [&](BatchResult) { finished.fetch_add(1); });
    }
  }
  EXPECT_EQ(finished.load(), 3 * kEach);

  // No server on this port: the call is retried on an alarm until its deadline.
  const int port = server.port();
  server.Stop();
  ClientOptions options;
  options.retry.initial_backoff = 100ms;
  options.retry.max_backoff = 200ms;
  std::atomic<bool> answered{false};
  const auto start = std::chrono::steady_clock::now();
  {
    Client client("127.0.0.1:" + std::to_string(port), options);
    client.PingAsync([&](grpc::Status s) { answered.store(!s.ok()); },
                     std::chrono::system_clock::now() + 1s);
  }
  EXPECT_TRUE(answered.load());
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
}

TEST(ClientRetry, WithoutRetriesAServerDownIsUnavailable) {
  auto server = std::make_unique<TestServer>();
  ClientOptions options;
  options.retry.max_attempts = 1;
  Client client(server->address(), options);
  ASSERT_TRUE(client.Ping().ok());
  server.reset();
  EXPECT_EQ(client.Ping().error_code(), grpc::StatusCode::UNAVAILABLE);
}

// gRPC shares a connection per address among a process's channels with equal arguments; a
// client with own_connections opens its own.
TEST(ClientConnections, SharedByDefaultOwnWhenAsked) {
  TestServer server;
  const auto connections = [&server] {
    return testing::EstablishedTcpConnections(-1, server.port());
  };
  Client first(server.address());
  Client second(server.address());
  ASSERT_TRUE(first.Ping().ok());
  ASSERT_TRUE(second.Ping().ok());
  EXPECT_EQ(connections(), 1);

  ClientOptions own;
  own.own_connections = true;
  Client third(server.address(), own);
  Client fourth(server.address(), own);
  ASSERT_TRUE(third.Ping().ok());
  ASSERT_TRUE(fourth.Ping().ok());
  EXPECT_EQ(connections(), 3);
  // Calls keep going over the connections already open.
  for (int k = 0; k < 10; ++k) ASSERT_TRUE((k % 2 == 0 ? third : fourth).Ping().ok());
  EXPECT_EQ(connections(), 3);
}

TEST(ClientRoundRobin, CallsSpreadOverTwoServers) {
  TestServer a, b;
  Client client("ipv4:127.0.0.1:" + std::to_string(a.port()) +
                ",127.0.0.1:" + std::to_string(b.port()));
  // round_robin picks READY subchannels only: wait until both are connected.
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(client.Ping().ok());
  const ObstacleMap map = BenchMap();
  for (int k = 0; k < 8 && (a.maps() == 0 || b.maps() == 0); ++k) {
    ASSERT_TRUE(client.PutObstacleMap(map).ok());
  }
  EXPECT_EQ(a.maps(), 1u);
  EXPECT_EQ(b.maps(), 1u);
  // A map neither server holds: every call is answered, whichever replica it reaches, and the
  // uploads after NOT_FOUND reach both replicas within a few calls.
  const ObstacleMap fresh(tools::CircleFieldGrid(9, 1003));
  int uploads = 0;
  for (int k = 0; k < 8; ++k) {
    const Pose2 target(5.0 + k, 2.0, 0.3);
    const SolveResult r = client.Solve(target, fresh);
    ExpectConsistent(r, target);
    uploads += r.map_uploaded;
  }
  EXPECT_EQ(a.maps(), 2u);
  EXPECT_EQ(b.maps(), 2u);
  EXPECT_LE(uploads, 4);
}

}  // namespace
}  // namespace densik
