// The core enums and their wire values both ways, the flag names both ways, and the names of
// outcomes and status codes.
#include "densik/wire/enums.h"

#include <gtest/gtest.h>

#include "densik/wire/option_names.h"
#include "densik/wire/status_names.h"

namespace densik::wire {
namespace {

TEST(WireEnums, RoundTrips) {
  for (Avoidance a : {Avoidance::kNone, Avoidance::kA, Avoidance::kAB, Avoidance::kABC}) {
    EXPECT_EQ(FromWire(ToWire(a)), a);
  }
  for (SearchPreset p : {SearchPreset::kFast, SearchPreset::kBalanced, SearchPreset::kExact}) {
    EXPECT_EQ(FromWire(ToWire(p)), p);
  }
  for (SearchMode m : {SearchMode::kGreedy, SearchMode::kDepthFirst, SearchMode::kBeam}) {
    EXPECT_EQ(FromWire(ToWire(m)), m);
  }
  EXPECT_EQ(ToWire(Verdict::kConverged), v1::VERDICT_CONVERGED);
  EXPECT_EQ(ToWire(Verdict::kNotFound), v1::VERDICT_NOT_FOUND);
  EXPECT_EQ(ToWire(Verdict::kUnreachable), v1::VERDICT_UNREACHABLE);
  EXPECT_EQ(ToWire(Verdict::kBlocked), v1::VERDICT_BLOCKED);
}

TEST(WireEnums, UnspecifiedAndUnknownValues) {
  EXPECT_EQ(FromWire(v1::AVOIDANCE_UNSPECIFIED), Avoidance::kABC);
  EXPECT_FALSE(FromWire(static_cast<v1::Avoidance>(42)).has_value());
  EXPECT_FALSE(FromWire(v1::SEARCH_PRESET_UNSPECIFIED).has_value());
  EXPECT_TRUE(IsKnown(v1::SEARCH_PRESET_UNSPECIFIED));
  EXPECT_FALSE(IsKnown(static_cast<v1::SearchPreset>(42)));
  EXPECT_FALSE(FromWire(v1::SEARCH_MODE_UNSPECIFIED).has_value());
  EXPECT_TRUE(IsKnown(v1::SEARCH_MODE_UNSPECIFIED));
  EXPECT_FALSE(IsKnown(static_cast<v1::SearchMode>(42)));
}

TEST(WireEnums, FlagNamesBothWays) {
  for (const std::string& name : AvoidanceNames()) {
    EXPECT_EQ(AvoidanceNames()[static_cast<size_t>(AvoidanceFromName(name))], name);
  }
  EXPECT_EQ(AvoidanceFromName("bogus"), Avoidance::kABC);
  for (const std::string& name : SearchPresetNames()) {
    EXPECT_NE(SearchPresetFromName(name), v1::SEARCH_PRESET_UNSPECIFIED) << name;
  }
  EXPECT_EQ(SearchModeFromName("depth-first"), v1::SEARCH_MODE_DEPTH_FIRST);
  EXPECT_EQ(SearchModeFromName(""), v1::SEARCH_MODE_UNSPECIFIED);
}

TEST(WireEnums, Names) {
  EXPECT_STREQ(VerdictName(v1::VERDICT_BLOCKED), "BLOCKED");
  EXPECT_STREQ(VerdictName(v1::VERDICT_NOT_FOUND), "NOT_FOUND");
  EXPECT_STREQ(VerdictName(v1::VERDICT_UNSPECIFIED), "UNSPECIFIED");
  EXPECT_STREQ(OutcomeName(v1::OUTCOME_CONVERGED), "CONVERGED");
  EXPECT_STREQ(OutcomeName(v1::OUTCOME_NOT_CONVERGED), "NOT_CONVERGED");
  EXPECT_STREQ(OutcomeName(v1::OUTCOME_COLLISION), "COLLISION");
  EXPECT_STREQ(OutcomeName(v1::OUTCOME_UNREACHABLE), "UNREACHABLE");
  EXPECT_STREQ(OutcomeName(v1::OUTCOME_UNSPECIFIED), "UNSPECIFIED");
  EXPECT_EQ(StatusCodeName(grpc::StatusCode::OK), "OK");
  EXPECT_EQ(StatusCodeName(grpc::StatusCode::RESOURCE_EXHAUSTED), "RESOURCE_EXHAUSTED");
  EXPECT_EQ(StatusCodeName(grpc::StatusCode::UNAUTHENTICATED), "UNAUTHENTICATED");
}

}  // namespace
}  // namespace densik::wire
