// The grade table: the presets the simulator always had, the inference of
// a grade from the white noise, and limits that keep every preset's own
// parameters plausible while a 100 % scale error or a radian of axis angle
// is not.
#include "src/data/grade.h"

#include <gtest/gtest.h>

#include "src/base/error.h"
#include "src/model/earth.h"

namespace simucal {
namespace {

TEST(GradeTest, NamesRoundTripAndUnknownNamesListTheKnownOnes) {
  for (UnitGrade g : {UnitGrade::kNavigation, UnitGrade::kMems, UnitGrade::kConsumer}) {
    EXPECT_EQ(ParseUnitGrade(UnitGradeName(g)), g);
  }
  try {
    ParseUnitGrade("tactical");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("known: nav, mems, consumer"), std::string::npos) << e.what();
  }
}

TEST(GradeTest, TheWhiteNoiseOfEachPresetInfersItsGrade) {
  for (UnitGrade g : {UnitGrade::kNavigation, UnitGrade::kMems, UnitGrade::kConsumer}) {
    EXPECT_EQ(InferGrade(GradeDefaults(g).noise.arw_rad_sqrt_s()), g) << UnitGradeName(g);
  }
  // The real Xsens log's measured ARW, 1.946 deg/sqrt(h), is consumer grade.
  EXPECT_EQ(InferGrade(1.946 * kDegToRad / 60.0), UnitGrade::kConsumer);
}

// Several runs of one unit: the lowest grade their noise infers, whichever
// run it is; imu.grade decides when given.
TEST(GradeTest, SeveralRunsTakeTheLowestGradeTheirNoiseInfers) {
  const double nav = GradeDefaults(UnitGrade::kNavigation).noise.arw_rad_sqrt_s();
  const double mems = GradeDefaults(UnitGrade::kMems).noise.arw_rad_sqrt_s();
  const double consumer = GradeDefaults(UnitGrade::kConsumer).noise.arw_rad_sqrt_s();
  CampaignConfig config;
  EXPECT_EQ(LowestGradeOf(config, {nav, nav}), UnitGrade::kNavigation);
  EXPECT_EQ(LowestGradeOf(config, {nav, mems, nav}), UnitGrade::kMems);
  EXPECT_EQ(LowestGradeOf(config, {mems, nav}), UnitGrade::kMems);
  EXPECT_EQ(LowestGradeOf(config, {consumer, mems}), UnitGrade::kConsumer);
  config.grade = UnitGrade::kNavigation;
  EXPECT_EQ(LowestGradeOf(config, {nav, mems}), UnitGrade::kNavigation);
}

TEST(GradeTest, LimitsAdmitFiveSigmaOfTheGradeAndRefuseGrossValues) {
  for (UnitGrade g : {UnitGrade::kNavigation, UnitGrade::kMems, UnitGrade::kConsumer}) {
    const ExpectedMagnitudes m = GradeDefaults(g).magnitudes;
    for (int i = 0; i < kNumParams; ++i) {
      // A 5-sigma parameter of a unit of the grade is a unit, not an error.
      EXPECT_GT(PlausibleLimit(g, i), 5.0 * m.ForParam(i)) << UnitGradeName(g) << " " << ParamTable()[i].name;
      const ParamInfo& info = ParamTable()[i];
      // The 360-degree session: gyro scale 0.508 (51 %) and an
      // axis angle of 2.1 rad are beyond every grade.
      if (info.field == Field::kScale) {
        EXPECT_LT(PlausibleLimit(g, i), 0.508);
      }
      if (info.field == Field::kMisalign) {
        EXPECT_LT(PlausibleLimit(g, i), 2.1);
      }
    }
  }
}

}  // namespace
}  // namespace simucal
