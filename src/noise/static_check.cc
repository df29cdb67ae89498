#include "src/noise/static_check.h"

#include <algorithm>
#include <cmath>

#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/data/io/file_util.h"
#include "src/model/earth.h"

namespace simucal {

namespace {

// Norm of triad k (0 gyro, 1 accelerometer) of a - b.
double TriadDistance(const ChannelValues& a, const ChannelValues& b, int k) {
  double s = 0.0;
  for (int j = 3 * k; j < 3 * k + 3; ++j) s += (a[j] - b[j]) * (a[j] - b[j]);
  return std::sqrt(s);
}

double TriadNorm(const ChannelValues& a, int k) { return TriadDistance(a, ChannelValues{}, k); }

std::string Number(double v) { return FormatGeneral(v, 3); }
std::string Time(double t) { return FormatFixed(t, 3); }

}  // namespace

StaticCheck::StaticCheck(const StaticCheckOptions& options, double tau0_s, const std::string& path)
    : options_(options), path_(path) {
  per_window_ = std::max<int64_t>(2, std::llround(options_.window_s / tau0_s));
  first_.reserve(static_cast<size_t>(options_.reference_windows));
}

void StaticCheck::Add(double t0, double t1, int line, const ChannelValues& rate) {
  if (filled_ == 0) {
    current_ = Window{};
    current_.t0 = t0;
    current_.line = line;
    shift_ = rate;
    s1_.fill(0.0);
    s2_.fill(0.0);
  }
  for (int c = 0; c < kNoiseChannels; ++c) {
    const double d = rate[c] - shift_[c];
    s1_[c] += d;
    s2_[c] += d * d;
  }
  current_.t1 = t1;
  if (++filled_ == per_window_) Close();
}

void StaticCheck::Close() {
  const double n = static_cast<double>(filled_);
  for (int k = 0; k < 2; ++k) {
    double var = 0.0;
    for (int c = 3 * k; c < 3 * k + 3; ++c) var += (s2_[c] - s1_[c] * s1_[c] / n) / (n - 1.0);
    current_.scatter[k] = std::sqrt(std::max(0.0, var));
  }
  for (int c = 0; c < kNoiseChannels; ++c) current_.mean[c] = shift_[c] + s1_[c] / n;
  filled_ = 0;
  if (block_windows_ == 0) block_t0_ = current_.t0;
  for (int j = 0; j < 3; ++j) block_acc_[j] += current_.mean[3 + j];
  if (++block_windows_ == options_.reference_windows) {
    const double norm = std::sqrt(block_acc_[0] * block_acc_[0] + block_acc_[1] * block_acc_[1] +
                                  block_acc_[2] * block_acc_[2]);
    if (norm > 0.0) {
      double u[3];
      for (int j = 0; j < 3; ++j) u[j] = block_acc_[j] / norm;
      if (!have_direction_) {
        have_direction_ = true;
        std::copy(u, u + 3, direction_);
      } else {
        // The angle from the cross product's norm (accurate for small angles).
        const double cx = u[1] * direction_[2] - u[2] * direction_[1];
        const double cy = u[2] * direction_[0] - u[0] * direction_[2];
        const double cz = u[0] * direction_[1] - u[1] * direction_[0];
        const double dot = u[0] * direction_[0] + u[1] * direction_[1] + u[2] * direction_[2];
        const double angle = std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), dot);
        if (angle > tilt_rad_) {
          tilt_rad_ = angle;
          tilt_t0_ = block_t0_;
          tilt_t1_ = current_.t1;
        }
      }
    }
    block_windows_ = 0;
    std::fill(block_acc_, block_acc_ + 3, 0.0);
  }
  if (!have_reference_) {
    first_.push_back(current_);
    if (static_cast<int>(first_.size()) == options_.reference_windows) SetReference();
    return;
  }
  Check(current_, &last_);
  last_ = current_;
}

void StaticCheck::SetReference() {
  have_reference_ = true;
  still_since_ = first_.front().t0;
  for (int k = 0; k < 2; ++k) {
    std::vector<double> scatter, change, level;
    for (size_t i = 0; i < first_.size(); ++i) {
      scatter.push_back(first_[i].scatter[k]);
      level.push_back(TriadNorm(first_[i].mean, k));
      if (i > 0) change.push_back(TriadDistance(first_[i].mean, first_[i - 1].mean, k));
    }
    quiet_scatter_[k] = Median(scatter);
    quiet_change_[k] = Median(change);
    // A channel without noise (a simulation) has quiet levels of zero: the
    // floor is a part in 1e9 of the level, far above rounding.
    floor_[k] = 1e-9 * Median(level) + 1e-300;
  }
  for (size_t i = 0; i < first_.size(); ++i) Check(first_[i], i > 0 ? &first_[i - 1] : nullptr);
  last_ = first_.back();
  first_.clear();
  first_.shrink_to_fit();
}

void StaticCheck::Check(const Window& w, const Window* before) {
  ++checked_;
  static const char* const kSensor[2] = {"gyro", "accelerometer"};
  static const char* const kUnit[2] = {"rad/s", "m/s^2"};
  std::string why;
  for (int k = 0; k < 2 && why.empty(); ++k) {
    const double scatter_limit = options_.scatter_factor * quiet_scatter_[k] + floor_[k];
    if (w.scatter[k] > scatter_limit) {
      why = std::string("the ") + kSensor[k] + " samples scatter by " + Number(w.scatter[k]) + " " + kUnit[k] +
            ", over " + Number(options_.scatter_factor) + " times the " + Number(quiet_scatter_[k]) +
            " of the first " + std::to_string(options_.reference_windows) + " windows (vibration or motion)";
    } else if (before != nullptr) {
      const double change = TriadDistance(w.mean, before->mean, k);
      const double change_limit = options_.change_factor * quiet_change_[k] + floor_[k];
      if (change > change_limit) {
        why = std::string("the mean ") + (k == 0 ? "rotation rate" : "specific force") + " changes by " +
              Number(change) + " " + kUnit[k] + " from the window before, over " + Number(options_.change_factor) +
              " times the " + Number(quiet_change_[k]) + " of the first windows (a turn, a tilt or a step)";
      }
    }
  }
  if (why.empty()) return;
  throw InputError(path_, w.line,
                   "the log is not static at t = " + Time(w.t0) + " .. " + Time(w.t1) + " s: " + why +
                       "; the Allan deviation of a log with motion means nothing: give a static stretch with "
                       "--from_s/--to_s (static from t = " + Time(still_since_) + " to " + Time(w.t0) + " s)");
}

int StaticCheck::Finish() {
  if (!have_reference_ && first_.size() >= 3) SetReference();
  return checked_;
}

std::string StaticCheck::TiltNote() const {
  if (!have_reference_ || tilt_rad_ == 0.0) return "";
  // A block mean's angle noise: the windows' mean change (quiet_change_,
  // sqrt(2) times one window's noise) over g, averaged over the block.
  const double block_noise_rad = quiet_change_[1] / std::sqrt(2.0) / kStandardGravityMps2 /
                                 std::sqrt(static_cast<double>(options_.reference_windows));
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  constexpr double kTiltNoteRad = 0.1 * kDeg;
  if (tilt_rad_ <= std::max(kTiltNoteRad, 5.0 * block_noise_rad)) return "";
  return "the specific force turned by " + Number(tilt_rad_ / kDeg) + " deg from its direction over the first " +
         std::to_string(options_.reference_windows) + " windows (by t = " + Time(tilt_t0_) + " .. " +
         Time(tilt_t1_) + " s, " + Number(tilt_rad_ * 1e3) +
         " mg across g), too slowly for any window to show it: the mount tilted, or the accelerometer biases "
         "drifted across g by that much; the accelerometers' long averaging times hold it as a ramp that may not "
         "be the sensor's (give a stretch that held still with --from_s/--to_s, or level the mount)";
}

}  // namespace simucal
