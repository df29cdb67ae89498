#pragma once

// What the thermal fit needs of a log's thermometer columns (issue 17,
// long logs: a streamed run holds no column): the log's mean temperature,
// the thermometer noise, the means of its tenths and each static's and
// turn's temperature slope, accumulated sample by sample in passes, by the
// same code for a log in memory and for one streamed
// (ExtractMeasurementsStreamed): the same numbers, bit for bit, and memory
// independent of the log's length.

#include <array>
#include <cstddef>
#include <vector>

#include "src/data/campaign.h"

namespace simucal {

// The thermometer noise uses the differences of the first this many
// consecutive samples of each thermometer (the start of a long log is enough).
constexpr size_t kThermometerNoiseDiffs = 200000;

// The least-squares slope of the gyro thermometer over the samples of an
// interval (t0, t1], and the sum of the squared deviations of their times
// from their mean (the slope's sigma for white noise N is N / sqrt(stt));
// both 0 with fewer than 3 samples.
struct TemperatureSlope {
  double rate_c_per_s = 0.0;
  double stt_s2 = 0.0;
};

// The two passes of a TemperatureSlope over an interval's samples in time
// order: pass 0 the means of time and temperature, pass 1 the sums about them.
class TemperatureSlopeSums {
 public:
  void Add(int pass, double t, double temp_c);
  void EndPass(int pass);
  TemperatureSlope Result() const;

 private:
  size_t n_ = 0;
  double sum_t_ = 0.0, sum_temp_ = 0.0;  // pass 0; then the means
  double stt_ = 0.0, stT_ = 0.0;        // pass 1
};

// The slope over the samples of a log in memory with t0 < t <= t1.
TemperatureSlope TemperatureSlopeOf(const ImuLog& log, double t0, double t1);

// A log's thermometers, in brief.
struct LogTemperature {
  bool two_thermometers = false;  // temp_gyro_c and temp_acc_c (else temp_c)
  size_t samples = 0;             // the log's, with sample 0
  // The mean of both triads' temperatures over samples 1 .. n-1 (sample 0
  // stands for no interval); 0 below 2 samples.
  double mean_c = 0.0;
  // 1-sigma of one sample, degC, the larger of the two thermometers': 1.4826
  // times the median absolute difference of consecutive samples over sqrt 2.
  double noise_c = 0.0;
  // The means (both triads) of the ten equal tenths of samples 1 .. n-1;
  // empty below 20 samples.
  std::vector<double> tenths_c;
  // The same per triad, [0] the gyros' thermometer (or the one), [1] the
  // accelerometers' (with one thermometer: the same as [0]): a thermometer
  // stuck in one triad moves mean_c with the other's and shows only here.
  std::array<double, 2> triad_mean_c = {0.0, 0.0};
  std::array<std::vector<double>, 2> triad_tenths_c;
  // Streamed runs only (RunMeasurements::temperature): the slope of each
  // static and each turn over (t_start, t_end], in RunMeasurements order.
  std::vector<TemperatureSlope> static_slope, turn_slope;
};

// LogTemperature's whole-log numbers as the samples pass: pass 0 every
// sample from 0 on (count, mean, the noise's differences), pass 1 the same
// samples again (the tenths, which need the count). temp_acc_c null with
// one thermometer.
class LogTemperatureReducer {
 public:
  void Add(int pass, double temp_gyro_c, const double* temp_acc_c);
  void EndPass(int pass);
  LogTemperature Result() const { return out_; }

 private:
  LogTemperature out_;
  size_t i_ = 0;  // samples seen in this pass
  double sum_ = 0.0;
  std::array<double, 2> triad_sum_ = {0.0, 0.0};
  double prev_gyro_c_ = 0.0, prev_acc_c_ = 0.0;
  std::vector<double> diff_gyro_, diff_acc_;
  size_t window_ = 0, window_end_ = 0;  // pass 1: the tenth being summed, its end
};

// LogTemperatureReducer over a log in memory; the log must have a
// temperature column.
LogTemperature LogTemperatureOf(const ImuLog& log);

}  // namespace simucal
