// Every validation rule of the issue: the right status code, a message naming the field, and
// the server still serving afterwards.
#include <limits>

#include "test_support.h"

namespace densik::test {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

class ValidationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server::ServerConfig config = TestConfig();
    config.limits.max_batch = 50;
    config.limits.max_grid_cells = 100000;
    config.metrics_listen = "";
    server_ = StartServer(config).release();
  }
  static void TearDownTestSuite() { delete server_; }
  void SetUp() override { stub_ = v1::InverseKinematics::NewStub(Connect(server_->port())); }
  void TearDown() override {
    // The server keeps serving after every rejected request.
    v1::PingResponse pong;
    EXPECT_TRUE(stub_->Ping(Context().get(), {}, &pong).ok());
    v1::SolveRequest good;
    good.mutable_target()->set_x(10.0);
    good.mutable_target()->set_y(3.0);
    v1::SolveResponse response;
    const grpc::Status s = stub_->Solve(Context().get(), good, &response);
    EXPECT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(response.states_size(), 17);
  }

  static v1::SolveRequest ValidRequest() {
    v1::SolveRequest request;
    request.mutable_target()->set_x(8.0);
    request.mutable_target()->set_y(4.0);
    request.mutable_target()->set_theta(0.5);
    return request;
  }
  static v1::OccupancyGrid SmallGrid() {
    v1::OccupancyGrid grid;
    grid.mutable_origin()->set_x(-1.0);
    grid.mutable_origin()->set_y(-6.0);
    grid.set_resolution(0.1);
    grid.set_width(200);
    grid.set_height(180);
    std::string cells(200 * 180, '\0');
    cells[100 + 60 * 200] = 1;
    grid.set_cells(cells);
    return grid;
  }

  void ExpectSolveRejected(const v1::SolveRequest& request, grpc::StatusCode code,
                           const std::string& field) {
    v1::SolveResponse response;
    const grpc::Status s = stub_->Solve(Context().get(), request, &response);
    EXPECT_EQ(s.error_code(), code) << s.error_message();
    EXPECT_NE(s.error_message().find(field), std::string::npos)
        << "message '" << s.error_message() << "' does not name " << field;
  }
  void ExpectBatchRejected(const v1::SolveBatchRequest& request, grpc::StatusCode code,
                           const std::string& field) {
    v1::SolveBatchResponse response;
    const grpc::Status s = stub_->SolveBatch(Context().get(), request, &response);
    EXPECT_EQ(s.error_code(), code) << s.error_message();
    EXPECT_NE(s.error_message().find(field), std::string::npos)
        << "message '" << s.error_message() << "' does not name " << field;
  }
  void ExpectPutRejected(const v1::OccupancyGrid& grid, grpc::StatusCode code,
                         const std::string& field) {
    v1::PutObstacleMapRequest request;
    *request.mutable_grid() = grid;
    v1::PutObstacleMapResponse response;
    const grpc::Status s = stub_->PutObstacleMap(Context().get(), request, &response);
    EXPECT_EQ(s.error_code(), code) << s.error_message();
    EXPECT_NE(s.error_message().find(field), std::string::npos)
        << "message '" << s.error_message() << "' does not name " << field;
  }

  static server::Server* server_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
};

server::Server* ValidationTest::server_ = nullptr;

TEST_F(ValidationTest, NonFiniteTargetValues) {
  for (double bad : {kNaN, kInf, -kInf}) {
    v1::SolveRequest r = ValidRequest();
    r.mutable_target()->set_x(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "target.x");
    r = ValidRequest();
    r.mutable_target()->set_y(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "target.y");
    r = ValidRequest();
    r.mutable_target()->set_theta(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "target.theta");
  }
}

TEST_F(ValidationTest, MissingTarget) {
  v1::SolveRequest r = ValidRequest();
  r.clear_target();
  ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "target");
}

TEST_F(ValidationTest, NonFiniteGridValues) {
  for (double bad : {kNaN, kInf}) {
    v1::SolveRequest r = ValidRequest();
    *r.mutable_grid() = SmallGrid();
    r.mutable_grid()->mutable_origin()->set_x(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "grid.origin.x");
    r.mutable_grid()->mutable_origin()->set_x(0.0);
    r.mutable_grid()->mutable_origin()->set_y(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "grid.origin.y");
    r.mutable_grid()->mutable_origin()->set_y(0.0);
    r.mutable_grid()->set_resolution(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "grid.resolution");
  }
  // A finite origin and resolution whose far corner overflows.
  v1::SolveRequest r = ValidRequest();
  *r.mutable_grid() = SmallGrid();
  r.mutable_grid()->set_resolution(1e307);
  ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "grid");
}

TEST_F(ValidationTest, ZeroOrNegativeResolution) {
  for (double bad : {0.0, -0.1, -0.0}) {
    v1::SolveRequest r = ValidRequest();
    *r.mutable_grid() = SmallGrid();
    r.mutable_grid()->set_resolution(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "grid.resolution");
    ExpectPutRejected(r.grid(), grpc::StatusCode::INVALID_ARGUMENT, "grid.resolution");
  }
}

TEST_F(ValidationTest, CellCountDiffersFromWidthTimesHeight) {
  for (int delta : {-1, 1}) {
    v1::SolveRequest r = ValidRequest();
    *r.mutable_grid() = SmallGrid();
    r.mutable_grid()->set_width(r.grid().width() + delta);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "grid.cells");
    ExpectPutRejected(r.grid(), grpc::StatusCode::INVALID_ARGUMENT, "grid.cells");
  }
}

TEST_F(ValidationTest, GridOverTheCellLimit) {
  v1::OccupancyGrid grid = SmallGrid();
  grid.set_width(400);
  grid.set_height(400);  // 160,000 cells > 100,000
  grid.set_cells(std::string(400 * 400, '\0'));
  v1::SolveRequest r = ValidRequest();
  *r.mutable_grid() = grid;
  ExpectSolveRejected(r, grpc::StatusCode::RESOURCE_EXHAUSTED, "grid");
  ExpectPutRejected(grid, grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-grid-cells");
  // Huge sides whose product overflows 32 bits, with no cells at all.
  grid.set_width(1u << 20);
  grid.set_height(1u << 20);
  grid.clear_cells();
  ExpectPutRejected(grid, grpc::StatusCode::RESOURCE_EXHAUSTED, "grid");
  // A tiny grid at a resolution so fine that its sector padding exceeds the limit.
  grid = SmallGrid();
  grid.set_width(2);
  grid.set_height(2);
  grid.set_cells(std::string(4, '\0'));
  grid.set_resolution(1e-4);
  ExpectPutRejected(grid, grpc::StatusCode::RESOURCE_EXHAUSTED, "grid.resolution");
}

TEST_F(ValidationTest, BatchOverTheSizeLimitOrEmpty) {
  v1::SolveBatchRequest batch;
  ExpectBatchRejected(batch, grpc::StatusCode::INVALID_ARGUMENT, "targets");
  for (int k = 0; k < 51; ++k) *batch.add_targets() = ValidRequest().target();
  ExpectBatchRejected(batch, grpc::StatusCode::RESOURCE_EXHAUSTED, "targets");
  batch.mutable_targets()->RemoveLast();
  v1::SolveBatchResponse response;
  EXPECT_TRUE(stub_->SolveBatch(Context().get(), batch, &response).ok());
  EXPECT_EQ(response.results_size(), 50);
}

TEST_F(ValidationTest, BatchNamesTheBadTarget) {
  v1::SolveBatchRequest batch;
  for (int k = 0; k < 5; ++k) *batch.add_targets() = ValidRequest().target();
  batch.mutable_targets(3)->set_theta(kNaN);
  ExpectBatchRejected(batch, grpc::StatusCode::INVALID_ARGUMENT, "targets[3].theta");
}

TEST_F(ValidationTest, UnknownManipulator) {
  v1::SolveRequest r = ValidRequest();
  r.set_manipulator("paper-99");
  ExpectSolveRejected(r, grpc::StatusCode::NOT_FOUND, "manipulator");
  v1::GetManipulatorRequest get;
  get.set_name("no-such-arm");
  v1::Manipulator m;
  const grpc::Status s = stub_->GetManipulator(Context().get(), get, &m);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(s.error_message().find("no-such-arm"), std::string::npos);
  v1::SolveBatchRequest batch;
  batch.set_manipulator("paper-99");
  *batch.add_targets() = ValidRequest().target();
  ExpectBatchRejected(batch, grpc::StatusCode::NOT_FOUND, "manipulator");
}

TEST_F(ValidationTest, UnknownMapIdSaysToUpload) {
  v1::SolveRequest r = ValidRequest();
  r.set_map_id(std::string(64, 'a'));
  ExpectSolveRejected(r, grpc::StatusCode::NOT_FOUND, "PutObstacleMap");
  ExpectSolveRejected(r, grpc::StatusCode::NOT_FOUND, "map_id");
  // After uploading, the same kind of request succeeds.
  v1::PutObstacleMapRequest put;
  *put.mutable_grid() = SmallGrid();
  v1::PutObstacleMapResponse id;
  ASSERT_TRUE(stub_->PutObstacleMap(Context().get(), put, &id).ok());
  r.set_map_id(id.map_id());
  v1::SolveResponse response;
  EXPECT_TRUE(stub_->Solve(Context().get(), r, &response).ok());
}

TEST_F(ValidationTest, MalformedMapId) {
  for (const std::string& bad : std::vector<std::string>{
           "", "abc", std::string(64, 'A'), std::string(64, 'g'), std::string(65, 'a')}) {
    v1::SolveRequest r = ValidRequest();
    r.set_map_id(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "map_id");
  }
}

TEST_F(ValidationTest, UnknownEnumValues) {
  v1::SolveRequest r = ValidRequest();
  r.mutable_options()->set_avoidance(static_cast<v1::Avoidance>(99));
  ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "options.avoidance");
  r = ValidRequest();
  r.mutable_options()->set_search_mode(static_cast<v1::SearchMode>(7));
  ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "options.search_mode");
  v1::SolveBatchRequest batch;
  *batch.add_targets() = ValidRequest().target();
  batch.mutable_options()->set_avoidance(static_cast<v1::Avoidance>(-3));
  ExpectBatchRejected(batch, grpc::StatusCode::INVALID_ARGUMENT, "options.avoidance");
}

TEST_F(ValidationTest, NegativeOrNonFiniteTolerance) {
  for (double bad : {-0.1, -1e-300, kNaN, kInf}) {
    v1::SolveRequest r = ValidRequest();
    r.mutable_options()->set_tolerance(bad);
    ExpectSolveRejected(r, grpc::StatusCode::INVALID_ARGUMENT, "options.tolerance");
  }
}

TEST_F(ValidationTest, UnsetFieldsMeanTheirDefaults) {
  // Unset tolerance is 0.2, unset avoidance ABC: the same answer as when set explicitly.
  v1::SolveRequest unset = ValidRequest();
  *unset.mutable_grid() = SmallGrid();
  v1::SolveRequest explicit_defaults = unset;
  explicit_defaults.mutable_options()->set_tolerance(0.2);
  explicit_defaults.mutable_options()->set_avoidance(v1::AVOIDANCE_ABC);
  explicit_defaults.mutable_options()->set_search_mode(v1::SEARCH_MODE_GREEDY);
  v1::SolveResponse a, b;
  ASSERT_TRUE(stub_->Solve(Context().get(), unset, &a).ok());
  ASSERT_TRUE(stub_->Solve(Context().get(), explicit_defaults, &b).ok());
  EXPECT_TRUE(SameAnswer(a, b));
  EXPECT_EQ(a.converged(), a.collision_free() && a.error() <= 0.2);
  // A tolerance of exactly zero is valid.
  v1::SolveRequest zero = ValidRequest();
  zero.mutable_options()->set_tolerance(0.0);
  EXPECT_TRUE(stub_->Solve(Context().get(), zero, &a).ok());
  EXPECT_FALSE(a.converged() && a.error() > 0.0);
}

TEST_F(ValidationTest, PutObstacleMapNeedsAGrid) {
  v1::PutObstacleMapRequest put;
  v1::PutObstacleMapResponse response;
  const grpc::Status s = stub_->PutObstacleMap(Context().get(), put, &response);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("grid"), std::string::npos);
}

TEST_F(ValidationTest, InvalidStreamMessageEndsTheStreamAfterEarlierAnswers) {
  auto context = Context();
  auto stream = stub_->SolveStream(context.get());
  v1::SolveResponse response;
  ASSERT_TRUE(stream->Write(ValidRequest()));
  ASSERT_TRUE(stream->Read(&response));
  EXPECT_EQ(response.states_size(), 17);
  v1::SolveRequest bad = ValidRequest();
  bad.mutable_target()->set_y(kNaN);
  stream->Write(bad);
  EXPECT_FALSE(stream->Read(&response));
  stream->WritesDone();
  const grpc::Status s = stream->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("target.y"), std::string::npos) << s.error_message();
}

}  // namespace
}  // namespace densik::test
