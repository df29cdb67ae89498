// Noise identification of a static log (issue 14): the samples stream by
// once (StaticLogNoise::Add, a block at a time, memory independent of the
// log's length), checked for gaps and motion, into the Allan accumulator;
// Finish gives per channel the Allan deviation with its confidence interval
// and the fit of the noise terms (src/noise/noise_model.h).
//
// Samples follow the contract: sample i stands for (t[i-1], t[i]], the
// first sample of a file has no interval. A sample is used when its whole
// interval lies in [from_s, to_s]. Its value is the rate (rate logs: each
// sample weighs the same, so timestamp jitter does not enter) or the
// increment (increment logs), in SI. The sample interval tau0 is the mean
// interval of the samples used; a gap (an interval over 1.5 times the median
// of the first 64 intervals) or an interval under half of it is an error
// naming its time.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "src/data/campaign.h"
#include "src/data/io/campaign_io.h"
#include "src/noise/allan.h"
#include "src/noise/noise_model.h"
#include "src/noise/static_check.h"

namespace simucal {

// "gx", "gy", "gz", "ax", "ay", "az".
const char* NoiseChannelName(int channel);
inline bool IsGyroChannel(int channel) { return channel < 3; }

struct NoiseOptions {
  AllanOptions allan;
  NoiseFitOptions fit;
  StaticCheckOptions static_check;
  bool check_static = true;
  double from_s = -std::numeric_limits<double>::infinity();
  double to_s = std::numeric_limits<double>::infinity();
  // The longest averaging time wanted (0: a ninth of the log); a log shorter
  // than 9 times it is an error.
  double max_tau_s = 0.0;
  double confidence_z = 1.0;  // the interval adev_low .. adev_high, in normal sigmas
};

struct ChannelNoise {
  std::vector<double> tau_s, avar, adev, adev_low, adev_high, edf;
  std::vector<AllanPoint> points;  // m, stride and terms of each tau
  NoiseFit fit;
};

struct NoiseResult {
  std::string source;  // the log's path
  OutputKind kind = OutputKind::kRate;
  double t_first = 0.0, t_last = 0.0;  // start of the first interval used, end of the last
  int64_t intervals = 0;
  double tau0_s = 0.0;
  int static_windows = 0;  // windows the motion check saw (0: not checked)
  std::string static_note;  // what the motion check saw but does not refuse (StaticCheck::TiltNote)
  double window_s = 0.0;
  NoiseOptions options;
  std::array<ChannelNoise, kNoiseChannels> channels;

  double duration_s() const { return t_last - t_first; }
};

class StaticLogNoise {
 public:
  // kind: what the values are (rate or increment, SI); path names the log.
  StaticLogNoise(OutputKind kind, const NoiseOptions& options, const std::string& path);

  // The next block of samples in file order (SI: StreamImuSi). False once
  // past to_s: the rest of the file is not needed.
  bool Add(const ImuBlock& block);
  // The curves and fits. Throws InputError when the log (the range) is too
  // short for the averaging times asked.
  NoiseResult Finish();

 private:
  void Use(double t0, double t1, int line, const std::array<double, 6>& v);
  void Start();  // the first intervals seen: the nominal interval, then checks

  NoiseOptions options_;
  std::string path_;
  OutputKind kind_;
  AllanAccumulator allan_;
  bool have_previous_ = false;
  double t_previous_ = 0.0;
  bool past_end_ = false;
  // The first intervals, held until the median interval is known.
  struct Held {
    double t0, t1;
    int line;
    std::array<double, 6> v;
  };
  std::vector<Held> held_;
  bool started_ = false;
  double nominal_dt_ = 0.0;
  std::unique_ptr<StaticCheck> check_;
  double t_first_ = 0.0, t_last_ = 0.0;
  int64_t used_ = 0;
  // The velocity increment summed over the intervals used and their time:
  // the mean specific force, which a log at rest holds at 1 g.
  std::array<double, 3> dv_sum_{};
  double dt_sum_ = 0.0;
};

// The same for a log in memory (SI).
NoiseResult AnalyzeNoise(const ImuLog& log, const NoiseOptions& options, const std::string& path);

}  // namespace simucal
