#include "src/data/log_temperature.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

namespace simucal {

namespace {

double MedianAbsDiffNoise(std::vector<double> d) {
  if (d.empty()) return 0.0;
  const size_t n = d.size();
  std::nth_element(d.begin(), d.begin() + n / 2, d.end());
  return 1.4826 * d[n / 2] / std::sqrt(2.0);
}

}  // namespace

void TemperatureSlopeSums::Add(int pass, double t, double temp_c) {
  if (pass == 0) {
    sum_t_ += t;
    sum_temp_ += temp_c;
    ++n_;
    return;
  }
  const double dt = t - sum_t_;
  stt_ += dt * dt;
  stT_ += dt * (temp_c - sum_temp_);
}

void TemperatureSlopeSums::EndPass(int pass) {
  if (pass != 0 || n_ == 0) return;
  sum_t_ /= static_cast<double>(n_);  // the means from here on
  sum_temp_ /= static_cast<double>(n_);
}

TemperatureSlope TemperatureSlopeSums::Result() const {
  if (n_ < 3 || !(stt_ > 0.0)) return {};
  return {stT_ / stt_, stt_};
}

TemperatureSlope TemperatureSlopeOf(const ImuLog& log, double t0, double t1) {
  CHECK(log.HasTemperature());
  const auto first = std::upper_bound(log.t.begin(), log.t.end(), t0);
  const auto last = std::upper_bound(log.t.begin(), log.t.end(), t1);
  const size_t a = static_cast<size_t>(first - log.t.begin()), b = static_cast<size_t>(last - log.t.begin());
  TemperatureSlopeSums sums;
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = a; i < b; ++i) sums.Add(pass, log.t[i], log.GyroTempC(i));
    sums.EndPass(pass);
  }
  return sums.Result();
}

void LogTemperatureReducer::Add(int pass, double temp_gyro_c, const double* temp_acc_c) {
  const size_t i = i_++;
  const double acc_c = temp_acc_c != nullptr ? *temp_acc_c : temp_gyro_c;
  if (pass == 0) {
    out_.two_thermometers = temp_acc_c != nullptr;
    if (i > 0) {
      sum_ += 0.5 * (temp_gyro_c + acc_c);
      triad_sum_[0] += temp_gyro_c;
      triad_sum_[1] += acc_c;
      if (diff_gyro_.size() < kThermometerNoiseDiffs) {
        diff_gyro_.push_back(std::abs(temp_gyro_c - prev_gyro_c_));
        if (temp_acc_c != nullptr) diff_acc_.push_back(std::abs(*temp_acc_c - prev_acc_c_));
      }
    }
    prev_gyro_c_ = temp_gyro_c;
    prev_acc_c_ = acc_c;
    return;
  }
  if (i == 0 || out_.samples < 20) return;
  const size_t n = out_.samples - 1;
  if (i >= window_end_) {
    const size_t begin = 1 + n * window_ / 10;
    out_.tenths_c.push_back(sum_ / static_cast<double>(window_end_ - begin));
    for (int k = 0; k < 2; ++k) {
      out_.triad_tenths_c[k].push_back(triad_sum_[k] / static_cast<double>(window_end_ - begin));
    }
    sum_ = 0.0;
    triad_sum_ = {0.0, 0.0};
    ++window_;
    window_end_ = 1 + n * (window_ + 1) / 10;
  }
  sum_ += 0.5 * (temp_gyro_c + acc_c);
  triad_sum_[0] += temp_gyro_c;
  triad_sum_[1] += acc_c;
}

void LogTemperatureReducer::EndPass(int pass) {
  if (pass == 0) {
    out_.samples = i_;
    if (i_ >= 2) {
      out_.mean_c = sum_ / static_cast<double>(i_ - 1);
      for (int k = 0; k < 2; ++k) out_.triad_mean_c[k] = triad_sum_[k] / static_cast<double>(i_ - 1);
    }
    out_.noise_c = std::max(MedianAbsDiffNoise(std::move(diff_gyro_)), MedianAbsDiffNoise(std::move(diff_acc_)));
    diff_gyro_ = diff_acc_ = std::vector<double>();
    sum_ = 0.0;
    triad_sum_ = {0.0, 0.0};
    window_ = 0;
    window_end_ = 1 + (i_ > 0 ? i_ - 1 : 0) / 10;
  } else if (out_.samples >= 20) {
    CHECK_EQ(i_, out_.samples) << "pass 1 saw other samples than pass 0";
    const size_t n = out_.samples - 1;
    const double count = static_cast<double>(1 + n - (1 + n * window_ / 10));
    out_.tenths_c.push_back(sum_ / count);
    for (int k = 0; k < 2; ++k) out_.triad_tenths_c[k].push_back(triad_sum_[k] / count);
  }
  i_ = 0;
}

LogTemperature LogTemperatureOf(const ImuLog& log) {
  CHECK(log.HasTemperature());
  LogTemperatureReducer reducer;
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = 0; i < log.size(); ++i) {
      reducer.Add(pass, log.temp_gyro_c[i], log.temp_acc_c.empty() ? nullptr : &log.temp_acc_c[i]);
    }
    reducer.EndPass(pass);
  }
  return reducer.Result();
}

}  // namespace simucal
