// Monte Carlo of the extended model's selection (issue 16): how often
// `--model auto` keeps a group of extended terms the unit has at a given
// multiple of its sigma, and how often it keeps one the unit does not have.
// Trials run in threads, each seeded from (seed, trial); results in trial
// order, the same for any thread count.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "problems/joint_problem.h"
#include "src/sim/simulator.h"

namespace simucal {

struct ModelStudyOptions {
  SimulatorOptions simulator;  // runs = 1; seed and extended terms replaced per trial
  int trials = 100;
  int threads = 1;
  uint64_t seed = 1;
  // Each term of a present group at this many of its sigmas (random sign).
  double present_sigmas = 10.0;
  JointOptions joint;  // model set to auto by the study
};

struct ModelStudyResult {
  int trials = 0;
  // The size unit: each term's sigma from an extended fit of a campaign
  // without the terms (seed `seed`, trial -1); NaN where not observable.
  std::array<double, kNumExtParams> sigma{};
  // Campaigns with every group present at present_sigmas, and without any:
  // per group how many kept it; and how many without kept any group.
  std::array<int, kNumExtGroups> kept_present{}, kept_absent{};
  int any_kept_absent = 0;
  // The chi-square drops of the absent groups (for their distribution).
  std::array<std::vector<double>, kNumExtGroups> drop_absent;
  std::array<int, kNumExtGroups> dof{};
};

ModelStudyResult RunModelStudy(const ModelStudyOptions& options, const std::function<void(int, int)>& progress);

// The table: per group the keep rate when present and the false-alarm rate
// when absent, with binomial 95 % intervals.
std::string FormatModelStudy(const ModelStudyResult& r, const ModelStudyOptions& options);

}  // namespace simucal
