// The paper's plan and the contract's plan rules.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/model/earth.h"
#include "src/base/error.h"
#include "src/plan/plan.h"
#include "src/plan/plan_make.h"

namespace simucal {
namespace {

using ::testing::HasSubstr;

std::string ValidationMessage(const Plan& plan) {
  try {
    ValidatePlan(plan, "plan.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PlanTest, DefaultPlanIsThePapersProgram) {
  const Plan plan = DefaultPlan();
  EXPECT_EQ(ValidationMessage(plan), "");
  EXPECT_EQ(plan.StaticIndices().size(), 9u + 3u * 4u);
  EXPECT_EQ(plan.RotationIndices().size(), 9u);
  int setups = 0;
  for (int i : plan.StaticIndices()) setups += plan.IsSetUp(i) ? 1 : 0;
  EXPECT_EQ(setups, 12);  // the nine attitudes and the first static of each series
  // The nine attitudes: up/down of every axis and the three symmetric pairs.
  const double s = 1.0 / std::sqrt(2.0);
  EXPECT_EQ(plan.steps[plan.Find("A1")].up_b, Vec3<double>(1, 0, 0));
  EXPECT_EQ(plan.steps[plan.Find("A6")].up_b, Vec3<double>(0, 0, -1));
  EXPECT_EQ(plan.steps[plan.Find("A7")].up_b, Vec3<double>(s, -s, 0));
  // Series 1: north = X, up = Y; 180 about north, up, north (method.md 4).
  const Step& p0 = plan.steps[plan.Find("S1P0")];
  EXPECT_EQ(p0.north_b, Vec3<double>(1, 0, 0));
  EXPECT_EQ(p0.up_b, Vec3<double>(0, 1, 0));
  EXPECT_EQ(plan.steps[plan.Find("S1P1")].up_b, Vec3<double>(0, -1, 0));
  EXPECT_EQ(plan.steps[plan.Find("S1P1")].north_b, Vec3<double>(1, 0, 0));
  EXPECT_EQ(plan.steps[plan.Find("S1R2")].axis, GeoAxis::kUp);
  EXPECT_EQ(plan.steps[plan.Find("S1P2")].north_b, Vec3<double>(-1, 0, 0));
  EXPECT_EQ(plan.steps[plan.Find("S2P0")].north_b, Vec3<double>(0, 1, 0));
  EXPECT_EQ(plan.steps[plan.Find("S3P0")].up_b, Vec3<double>(1, 0, 0));
  // Every gyro axis is the turn axis of some turn about north or up.
  for (int axis = 0; axis < 3; ++axis) {
    bool horizontal = false;
    for (int r : plan.RotationIndices()) {
      const Step& st = plan.steps[r];
      const Mat3<double> l = plan.steps[r - 1].Attitude();
      const Vec3<double> axis_b = l.transpose() * GeoUnit(st.axis);
      if (st.axis == GeoAxis::kNorth && std::abs(std::abs(axis_b[axis]) - 1.0) < 1e-12) horizontal = true;
    }
    EXPECT_TRUE(horizontal) << "axis " << axis << " never turned about a horizontal axis";
  }
}

TEST(PlanTest, RotationMustStandBetweenTwoStatics) {
  Plan plan = DefaultPlan();
  Step extra = plan.steps[plan.Find("S1R1")];
  extra.id = "X1";
  extra.line = 77;
  plan.steps[plan.Find("S1R1")].line = 76;
  plan.steps.insert(plan.steps.begin() + plan.Find("S1R1") + 1, extra);
  // Two rotations in a row: the first is the one without a static after it.
  EXPECT_THAT(ValidationMessage(plan), HasSubstr("plan.yaml:76: step 'S1R1': a rotation must stand between two static steps"));
  Plan first = DefaultPlan();
  first.steps.insert(first.steps.begin(), extra);
  EXPECT_THAT(ValidationMessage(first), HasSubstr("between two static steps"));
  Plan last = DefaultPlan();
  last.steps.push_back(extra);
  EXPECT_THAT(ValidationMessage(last), HasSubstr("between two static steps"));
}

TEST(PlanTest, UpAndNorthMustBeOrthogonalWithinOneDegree) {
  Plan plan = DefaultPlan();
  Step& a3 = plan.steps[plan.Find("A3")];
  a3.line = 12;
  const double ok = 0.9 * kDegToRad, bad = 1.1 * kDegToRad;
  a3.north_b = Vec3<double>(0, std::sin(ok), std::cos(ok));
  EXPECT_EQ(ValidationMessage(plan), "");
  a3.north_b = Vec3<double>(0, std::sin(bad), std::cos(bad));
  EXPECT_THAT(ValidationMessage(plan), HasSubstr("plan.yaml:12: step 'A3': up and north are not orthogonal within 1 degree"));
}

TEST(PlanTest, StaticAfterATurnMustBeTheProgrammedTurnOfTheStaticBefore) {
  Plan plan = DefaultPlan();
  Step& p1 = plan.steps[plan.Find("S2P1")];
  p1.line = 40;
  // 0.9 deg off is accepted, 1.5 deg is not.
  const Mat3<double> l = p1.Attitude();
  for (double off_deg : {0.9, 1.5}) {
    const Mat3<double> turned = RotationAbout<double>(GeoUnit(GeoAxis::kEast), off_deg * kDegToRad) * l;
    p1.up_b = UpOf(turned);
    p1.north_b = NorthOf(turned);
    const std::string msg = ValidationMessage(plan);
    if (off_deg < 1.0) {
      EXPECT_EQ(msg, "");
    } else {
      EXPECT_THAT(msg, HasSubstr("plan.yaml:40: static 'S2P1' after rotation 'S2R1' is not the programmed turn of static 'S2P0'"));
    }
  }
  // A 90-degree turn the wrong way round is caught.
  Plan quarter = DefaultPlan();
  Step& r = quarter.steps[quarter.Find("S1R2")];
  r.angle_rad = kPi / 2;
  Step& after = quarter.steps[quarter.Find("S1P2")];
  const Mat3<double> wrong = RotationAbout<double>(GeoUnit(GeoAxis::kUp), -kPi / 2) *
                             quarter.steps[quarter.Find("S1P1")].Attitude();
  after.up_b = UpOf(wrong);
  after.north_b = NorthOf(wrong);
  EXPECT_THAT(ValidationMessage(quarter), HasSubstr("is not the programmed turn"));
}

TEST(PlanTest, DuplicateIdsAreRejected) {
  Plan plan = DefaultPlan();
  plan.steps[plan.Find("A2")].id = "A1";
  EXPECT_THAT(ValidationMessage(plan), HasSubstr("step 'A1': duplicate step id"));
}

}  // namespace
}  // namespace simucal
