// The accuracy study (issue 3, item 6): reproducible for any thread count,
// its CSV one row per roughness x method x iteration x parameter.
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "src/base/error.h"
#include "src/methods/study.h"

namespace simucal {
namespace {

AccuracyStudyOptions Small(int threads) {
  AccuracyStudyOptions o;
  o.trials = 6;
  o.roughness_deg = {1.0, 2.0};
  o.threads = threads;
  return o;
}

TEST(StudyTest, ResultsDoNotDependOnTheThreadCount) {
  int calls = 0;
  const AccuracyStudy one = RunAccuracyStudy(Small(1), [&](double, int, int) { ++calls; });
  const AccuracyStudy three = RunAccuracyStudy(Small(3), nullptr);
  EXPECT_EQ(calls, 12);  // once per campaign
  EXPECT_EQ(AccuracyStudyCsv(one), AccuracyStudyCsv(three));
  EXPECT_EQ(FormatAccuracyStudy(one, true), FormatAccuracyStudy(three, true));
}

TEST(StudyTest, CsvHasOneRowPerRoughnessMethodIterationAndParameter) {
  const AccuracyStudy s = RunAccuracyStudy(Small(2), nullptr);
  std::istringstream csv(AccuracyStudyCsv(s));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "roughness_deg,method,iteration,parameter,relation,simulated,predicted,change_orders");
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    // Sequential, first iteration: the relations agree with the simulation
    // to three digits and more (tests/analytic_errors_test.cc).
    if (line.rfind("1,sequential,1,acc_", 0) == 0) {
      std::vector<std::string> f;
      std::stringstream ss(line);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      ASSERT_EQ(f.size(), 7u) << line;  // no change_orders on iteration 1
      EXPECT_EQ(f[4], "first_order");
      EXPECT_NEAR(std::stod(f[6]) / std::stod(f[5]), 1.0, 1e-3) << line;
    }
  }
  // 2 roughnesses x 3 methods x 2 iterations x 21 parameters.
  EXPECT_EQ(rows, 2 * 3 * 2 * kNumParams);
}

TEST(StudyTest, RelationsNeedNoSamplesAndASubsetSimulatesOnlyWhatTheyLack) {
  // The relations see only the truth and the table: drawn without samples
  // they give the same sums. The sequential method's relations are all
  // first order, so it is not run; the scalar method (a bound and no
  // stage-4 relation with the measured direction) runs on the first three
  // trials only, the same campaigns as a study of three trials.
  AccuracyStudyOptions o = Small(2);
  o.methods = {StudyMethodByName("sequential"), StudyMethodByName("scalar")};
  const AccuracyStudy full = RunAccuracyStudy(o, nullptr);
  o.simulated_trials = 3;
  const AccuracyStudy subset = RunAccuracyStudy(o, nullptr);
  o.simulated_trials = 0;
  o.trials = 3;
  const AccuracyStudy first3 = RunAccuracyStudy(o, nullptr);
  for (size_t r = 0; r < full.rows.size(); ++r) {
    const StudyMethodSums& seq = subset.rows[r].methods[0];
    const StudyMethodSums& sca = subset.rows[r].methods[1];
    EXPECT_EQ(seq.simulated, 0);
    EXPECT_EQ(sca.simulated, 3);
    EXPECT_EQ(full.rows[r].methods[1].simulated, 6);
    for (int k = 0; k < 2; ++k) {
      for (int i = 0; i < kNumParams; ++i) {
        EXPECT_EQ(seq.predicted2[k][i], full.rows[r].methods[0].predicted2[k][i]);
        EXPECT_EQ(sca.predicted2[k][i], full.rows[r].methods[1].predicted2[k][i]);
        EXPECT_EQ(seq.simulated2[k][i], 0.0);
        EXPECT_EQ(sca.simulated2[k][i], first3.rows[r].methods[1].simulated2[k][i]);
      }
    }
  }
}

TEST(StudyTest, RejectsAnUnknownMethodAndABadRoughness) {
  EXPECT_THROW(StudyMethodByName("joint"), InputError);
  AccuracyStudyOptions o = Small(1);
  o.roughness_deg = {0.0};
  EXPECT_THROW(ValidateStudyOptions(o), InputError);
}

}  // namespace
}  // namespace simucal
