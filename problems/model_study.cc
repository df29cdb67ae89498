#include "problems/model_study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "problems/joint_calibration.h"
#include "src/base/parallel.h"
#include "src/sim/random.h"

namespace simucal {

namespace {

struct Outcome {
  unsigned kept_present = 0, kept_absent = 0;
  std::array<double, kNumExtGroups> drop_absent{};
};

JointResult Fit(const SimulatorOptions& so, const JointOptions& joint) {
  const SimulatedCampaign c = Simulate(so);
  const SimulatedRun& run = c.runs[0];
  const RunMeasurements m = ExtractMeasurements(run.log, run.segments, c.plan, "simulated");
  return CalibrateJoint(m, &c.plan, c.config, c.site, joint).result;
}

unsigned Kept(const JointResult& r) {
  unsigned kept = 0;
  for (ExtGroup g : kExtGroups) {
    for (const ModelGroupTest& t : r.model_tests) {
      if (t.group == ExtGroupName(g) && t.kept) kept |= ExtGroupBit(g);
    }
  }
  return kept;
}

}  // namespace

ModelStudyResult RunModelStudy(const ModelStudyOptions& options, const std::function<void(int, int)>& progress) {
  ModelStudyResult out;
  out.trials = options.trials;
  SimulatorOptions base = options.simulator;
  base.runs = 1;
  base.extended_magnitudes = ExtendedTermMagnitudes{};
  base.extended.reset();
  // The pilot: each term's sigma on a campaign without the terms.
  {
    SimulatorOptions so = base;
    so.seed = MixSeed(options.seed, 0, 11);
    JointOptions jo = options.joint;
    jo.model = ModelChoice::kExtended;
    const JointResult pilot = Fit(so, jo);
    for (int i = 0; i < kNumExtParams; ++i) out.sigma[i] = pilot.extended_sigma[i];
    for (ExtGroup g : kExtGroups) {
      for (int i = ExtGroupOffset(g); i < ExtGroupOffset(g) + ExtGroupSize(g); ++i) {
        out.dof[static_cast<int>(g)] += pilot.extended_observable[i];
      }
    }
  }
  std::vector<Outcome> outcomes(options.trials);
  JointOptions jo = options.joint;
  jo.model = ModelChoice::kAuto;
  ParallelFor(
      options.trials, options.threads,
      [&](int trial) {
        Outcome& o = outcomes[trial];
        SimulatorOptions absent = base;
        absent.seed = MixSeed(options.seed, static_cast<uint64_t>(trial), 12);
        const JointResult ra = Fit(absent, jo);
        o.kept_absent = Kept(ra);
        for (const ModelGroupTest& t : ra.model_tests) {
          for (ExtGroup g : kExtGroups) {
            if (t.group == ExtGroupName(g)) o.drop_absent[static_cast<int>(g)] = t.chi_square_drop;
          }
        }
        SimulatorOptions present = base;
        present.seed = MixSeed(options.seed, static_cast<uint64_t>(trial), 13);
        NormalStream rng(MixSeed(options.seed, static_cast<uint64_t>(trial), 14));
        Extended e;
        for (int i = 0; i < kNumExtParams; ++i) {
          const double s = std::isfinite(out.sigma[i]) ? out.sigma[i] : 0.0;
          e.At(i) = (rng.Normal() < 0.0 ? -1.0 : 1.0) * options.present_sigmas * s;
        }
        e.modelled = kAllExtGroups;
        present.extended = e;
        o.kept_present = Kept(Fit(present, jo));
      },
      [&](int done) {
        if (progress) progress(done, options.trials);
      });
  for (const Outcome& o : outcomes) {
    for (ExtGroup g : kExtGroups) {
      const int k = static_cast<int>(g);
      out.kept_present[k] += (o.kept_present & ExtGroupBit(g)) != 0;
      out.kept_absent[k] += (o.kept_absent & ExtGroupBit(g)) != 0;
      out.drop_absent[k].push_back(o.drop_absent[k]);
    }
    out.any_kept_absent += o.kept_absent != 0;
  }
  return out;
}

namespace {

// Wilson's 95 % interval of a binomial proportion k/n.
void Wilson(int k, int n, double* lo, double* hi) {
  const double z = 1.96, p = static_cast<double>(k) / n;
  const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
  const double half = z * std::sqrt(p * (1 - p) / n + z * z / (4.0 * n * n)) / (1 + z * z / n);
  *lo = std::max(0.0, centre - half);
  *hi = std::min(1.0, centre + half);
}

}  // namespace

std::string FormatModelStudy(const ModelStudyResult& r, const ModelStudyOptions& options) {
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "%d trials; present terms at %.3g sigma; false-alarm probability %.3g per group\n"
                "%-34s %4s %22s %22s %10s\n",
                r.trials, options.present_sigmas, options.joint.model_false_alarm, "group", "dof",
                "kept when present", "kept when absent", "mean drop");
  out += buf;
  for (ExtGroup g : kExtGroups) {
    const int k = static_cast<int>(g);
    double lo1, hi1, lo2, hi2;
    Wilson(r.kept_present[k], r.trials, &lo1, &hi1);
    Wilson(r.kept_absent[k], r.trials, &lo2, &hi2);
    double mean = 0.0;
    for (double d : r.drop_absent[k]) mean += d / r.drop_absent[k].size();
    std::snprintf(buf, sizeof(buf), "%-34s %4d %6.1f %% [%5.1f, %5.1f] %6.1f %% [%5.1f, %5.1f] %10.2f\n",
                  ExtGroupName(g), r.dof[k], 100.0 * r.kept_present[k] / r.trials, 100 * lo1, 100 * hi1,
                  100.0 * r.kept_absent[k] / r.trials, 100 * lo2, 100 * hi2, mean);
    out += buf;
  }
  double lo, hi;
  Wilson(r.any_kept_absent, r.trials, &lo, &hi);
  std::snprintf(buf, sizeof(buf), "any group kept on a campaign without terms: %.1f %% [%.1f, %.1f]\n",
                100.0 * r.any_kept_absent / r.trials, 100 * lo, 100 * hi);
  out += buf;
  return out;
}

}  // namespace simucal
