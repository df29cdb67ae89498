// Motion and steps in a log that should be static, found while it streams
// by (memory independent of its length), with the window statistics of
// src/data/segmentation.h: samples are cut into windows of about window_s;
// each window has, per triad, a sample scatter (root of the summed per-axis
// variances of the single-sample rates) and a mean. The first
// reference_windows windows set the quiet levels (medians: robust to a few
// windows with motion among them); afterwards every window's scatter must
// stay below scatter_factor times the quiet scatter, and its mean must
// differ from the window before by less than change_factor times the quiet
// change. Every noise term of a static sensor (white, flicker, random walk,
// ramp) changes the window mean by the same amount all along the log, so
// the quiet change of the first windows holds for the rest; motion adds
// scatter (vibration) or moves the mean (a turn, a tilt, a step of the bias).
#pragma once

#include <string>
#include <vector>

#include "src/noise/allan.h"

namespace simucal {

struct StaticCheckOptions {
  double window_s = 1.0;
  int reference_windows = 32;
  double scatter_factor = 4.0;
  double change_factor = 8.0;
};

class StaticCheck {
 public:
  // tau0_s: the sample interval (windows hold round(window_s / tau0_s) >= 2
  // samples); path names the log in messages.
  StaticCheck(const StaticCheckOptions& options, double tau0_s, const std::string& path);

  // One sample interval (t0, t1] (its sample on file line `line`) with its
  // mean rates (rad/s, m/s^2). Throws InputError naming the line and the
  // times of the window where the unit moves, and the still stretch before it.
  void Add(double t0, double t1, int line, const ChannelValues& rate);
  // Checks what the reference windows alone could not yet (a short log);
  // the windows checked (0: the log is too short for 3 windows, unchecked).
  // A last window shorter than the others is not checked.
  int Finish();
  // A slow turn of the specific force that no window-to-window change shows
  // (each step within the noise): the direction of the accelerometers' mean
  // over blocks of reference_windows windows against the first block's.
  // Beyond 0.1 deg, and five times the blocks' own angle noise, a note
  // (else empty): a tilt of the mount moves the accelerometers' means, and
  // the Allan deviation shows it as a ramp that is not the sensor's (a bias
  // drifting across g looks the same, so a note, not a refusal).
  std::string TiltNote() const;

 private:
  struct Window {
    double t0 = 0.0, t1 = 0.0;  // start of its first interval, end of its last
    int line = 0;               // of its first sample
    ChannelValues mean{};
    double scatter[2] = {0.0, 0.0};  // gyro, accelerometer
  };
  void Close();  // the window being filled is complete
  void Check(const Window& w, const Window* before);
  void SetReference();

  StaticCheckOptions options_;
  std::string path_;
  int64_t per_window_ = 2;
  // The window being filled: sums of rate - first rate, and their squares.
  int64_t filled_ = 0;
  int checked_ = 0;
  Window current_;
  ChannelValues shift_{}, s1_{}, s2_{};
  bool have_reference_ = false;
  std::vector<Window> first_;  // the reference windows, until the levels are set
  Window last_;                // the last window checked
  bool have_last_ = false;
  double quiet_scatter_[2] = {0.0, 0.0}, quiet_change_[2] = {0.0, 0.0};
  double floor_[2] = {0.0, 0.0};
  double still_since_ = 0.0;  // start of the first window
  // The tilt: the accelerometers' mean over the block being summed, the
  // first block's direction, and the largest angle from it (and where).
  double block_acc_[3] = {0.0, 0.0, 0.0};
  int block_windows_ = 0;
  double block_t0_ = 0.0;
  bool have_direction_ = false;
  double direction_[3] = {0.0, 0.0, 0.0};
  double tilt_rad_ = 0.0, tilt_t0_ = 0.0, tilt_t1_ = 0.0;
};

}  // namespace simucal
