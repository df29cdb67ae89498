#include "src/data/segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glog/logging.h>

#include "src/model/earth.h"
#include "src/base/error.h"
#include "src/base/statistics.h"
#include "src/model/frames.h"
#include "src/data/measurements.h"
#include "src/model/strapdown.h"

namespace simucal {

namespace {

constexpr double kRadToDeg = 180.0 / kPi;

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string General(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

std::string Direction(const Vec3<double>& v) {
  return "(" + Fixed(v[0], 3) + ", " + Fixed(v[1], 3) + ", " + Fixed(v[2], 3) + ")";
}

std::string Times(double t0, double t1) { return "t = " + Fixed(t0, 3) + " .. " + Fixed(t1, 3) + " s"; }

void CheckOptions(const SegmentationOptions& o) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("segmentation: " + what);
  };
  require(o.window_s > 0.0, "window_s must be positive");
  require(o.quiet_percentile > 0.0 && o.quiet_percentile < 1.0, "quiet_percentile must be in (0, 1)");
  require(o.scatter_factor > 0.0 && o.mean_factor > 0.0, "threshold factors must be positive");
  require(o.rest_rate_allowance >= 0.0 && o.acc_floor_rel >= 0.0, "floors must not be negative");
  require(o.min_static_s > 0.0, "min_static_s must be positive");
  require(o.settle_trim_s >= 0.0, "settle_trim_s must not be negative");
  require(o.up_tolerance_deg > 0.0 && o.up_tolerance_deg < 90.0, "up_tolerance_deg must be in (0, 90)");
  require(o.turn_tolerance_deg > 0.0 && o.turn_tolerance_deg < 90.0,
          "turn_tolerance_deg must be in (0, 90)");
  require(o.max_gap_samples >= 0, "max_gap_samples must not be negative");
  require(o.max_knock_s > 0.0, "max_knock_s must be positive");
}

// Sums over the samples [i0, i1) of one window.
struct Window {
  size_t i0 = 0, i1 = 0;
  size_t n = 0;            // samples used: [i0, i1) but those after a (short) gap
  bool after_gap = false;  // a long gap separates it from the window before
  double dt_s = 0.0;
  Vec3<double> dtheta = Vec3<double>::Zero();  // summed increments
  Vec3<double> dv = Vec3<double>::Zero();
  // Square root of the summed per-axis variances of the single-sample
  // rates (0 for a single sample).
  double gyro_scatter = 0.0, acc_scatter = 0.0;

  size_t samples() const { return n; }
  Vec3<double> gyro_rate() const { return dtheta / dt_s; }
  Vec3<double> acc_rate() const { return dv / dt_s; }
};

// s1, s2: sums of (x - x_first) and its square over n samples.
double Scatter(const Vec3<double>& s1, const Vec3<double>& s2, size_t n) {
  if (n < 2) return 0.0;
  const double var = (s2 - s1.cwiseAbs2() / static_cast<double>(n)).sum() / static_cast<double>(n - 1);
  return std::sqrt(std::max(0.0, var));
}

// The sums of samples [i0, i1) but those after a gap (dt over gap_limit_s).
Window Accumulate(const ImuLog& log, size_t i0, size_t i1, bool after_gap, double gap_limit_s) {
  Window w;
  w.i0 = i0;
  w.i1 = i1;
  w.after_gap = after_gap;
  Vec3<double> shift_g = Vec3<double>::Zero(), shift_a = Vec3<double>::Zero();
  Vec3<double> s1g = Vec3<double>::Zero(), s2g = Vec3<double>::Zero();
  Vec3<double> s1a = Vec3<double>::Zero(), s2a = Vec3<double>::Zero();
  for (size_t i = i0; i < i1; ++i) {
    const double dt = log.t[i] - log.t[i - 1];
    if (dt > gap_limit_s) continue;
    Vec3<double> dth, dv;
    log.Increment(i, &dth, &dv);
    const Vec3<double> rg = dth / dt, ra = dv / dt;
    if (w.n++ == 0) {
      shift_g = rg;
      shift_a = ra;
    }
    const Vec3<double> dg = rg - shift_g, da = ra - shift_a;
    s1g += dg;
    s2g += dg.cwiseAbs2();
    s1a += da;
    s2a += da.cwiseAbs2();
    w.dt_s += dt;
    w.dtheta += dth;
    w.dv += dv;
  }
  w.gyro_scatter = Scatter(s1g, s2g, w.n);
  w.acc_scatter = Scatter(s1a, s2a, w.n);
  return w;
}

// A gap of dt that ends a gap-free stretch: more than max_gap_samples missing.
bool LongGap(double dt, double median_dt_s, int max_gap_samples) {
  return MissingSamples(dt, median_dt_s) > max_gap_samples;
}

// Cuts samples [b, e) into windows: each stretch without a long gap into
// equal parts of about n_win samples. The first sample after any gap is not
// used (contract.md); the window after a long gap is marked.
void CutWindows(const ImuLog& log, size_t b, size_t e, size_t n_win, double gap_limit_s, double median_dt_s,
                int max_gap_samples, std::vector<Window>* out) {
  auto long_gap = [&](size_t i) {
    const double dt = log.t[i] - log.t[i - 1];
    return dt > gap_limit_s && LongGap(dt, median_dt_s, max_gap_samples);
  };
  bool after_gap = false;
  size_t r0 = std::max<size_t>(b, 1);
  while (r0 < e) {
    if (log.t[r0] - log.t[r0 - 1] > gap_limit_s) {
      after_gap = after_gap || long_gap(r0);
      ++r0;
      continue;
    }
    size_t r1 = r0 + 1;
    while (r1 < e && !long_gap(r1)) ++r1;
    const size_t m = r1 - r0;
    const size_t count = std::max<size_t>(1, (m + n_win / 2) / n_win);
    for (size_t k = 0; k < count; ++k) {
      Window w = Accumulate(log, r0 + m * k / count, r0 + m * (k + 1) / count, after_gap, gap_limit_s);
      if (w.n == 0) continue;
      after_gap = false;
      out->push_back(w);
    }
    r0 = r1;
  }
}

// Factor that brings the change of the mean between windows a and b to the
// noise of two nominal windows (a window mean's noise goes as 1/sqrt(n)).
double ChangeScale(const Window& a, const Window& b, size_t n_win) {
  const double n = static_cast<double>(n_win);
  return std::sqrt(0.5 * n * (1.0 / static_cast<double>(a.samples()) + 1.0 / static_cast<double>(b.samples())));
}

struct Thresholds {
  double gyro_scatter = 0.0, acc_scatter = 0.0;
  double gyro_change = 0.0, acc_change = 0.0;  // for nominal windows
};

// The windows of a whole log and the thresholds its quietest stretch sets.
struct Analysis {
  double median_dt_s = 0.0;
  double gap_limit_s = 0.0;
  size_t n_win = 0;
  std::vector<Window> windows;
  QuietLevels quiet;
  Thresholds thr;
};

Analysis Analyze(const ImuLog& log, const SegmentationOptions& o, const std::string& imu_path) {
  CheckOptions(o);
  if (log.size() < 3) throw InputError(imu_path, 0, "too few samples to find segments");
  Analysis a;
  a.median_dt_s = MedianDt(log);
  a.gap_limit_s = 1.5 * a.median_dt_s;
  a.n_win = static_cast<size_t>(std::max<long long>(2, std::llround(o.window_s / a.median_dt_s)));
  a.windows.reserve(log.size() / a.n_win + 16);
  CutWindows(log, 1, log.size(), a.n_win, a.gap_limit_s, a.median_dt_s, o.max_gap_samples, &a.windows);
  const std::vector<Window>& w = a.windows;

  std::vector<double> buf;
  buf.reserve(w.size());
  // The quiet_percentile of a window statistic: of the scatter over windows
  // of two samples or more, of the change over windows with a neighbour.
  auto quiet = [&](auto value, bool change) {
    buf.clear();
    for (size_t j = change ? 1 : 0; j < w.size(); ++j) {
      if (change ? !w[j].after_gap : w[j].samples() >= 2) buf.push_back(value(j));
    }
    return Quantile(&buf, o.quiet_percentile);
  };
  a.quiet.gyro_scatter = quiet([&](size_t j) { return w[j].gyro_scatter; }, false);
  a.quiet.acc_scatter = quiet([&](size_t j) { return w[j].acc_scatter; }, false);
  a.quiet.gyro_change = quiet(
      [&](size_t j) {
        return (w[j].gyro_rate() - w[j - 1].gyro_rate()).norm() / ChangeScale(w[j - 1], w[j], a.n_win);
      },
      true);
  a.quiet.acc_change = quiet(
      [&](size_t j) {
        return (w[j].acc_rate() - w[j - 1].acc_rate()).norm() / ChangeScale(w[j - 1], w[j], a.n_win);
      },
      true);
  // |f| at rest, for the accelerometer floor: the median over windows.
  buf.clear();
  for (const Window& x : w) buf.push_back(x.acc_rate().norm());
  const double f_rest = Quantile(&buf, 0.5);
  const double acc_floor = o.acc_floor_rel * f_rest;
  a.thr.gyro_scatter = o.scatter_factor * a.quiet.gyro_scatter + o.rest_rate_allowance;
  a.thr.acc_scatter = o.scatter_factor * a.quiet.acc_scatter + acc_floor;
  a.thr.gyro_change = o.mean_factor * a.quiet.gyro_change + o.rest_rate_allowance;
  a.thr.acc_change = o.mean_factor * a.quiet.acc_change + acc_floor;
  return a;
}

// A static found in the samples.
struct FoundStatic {
  size_t k0 = 0, k1 = 0;          // trimmed samples [k0, k1)
  double t0 = 0.0, t1 = 0.0;      // their interval (t[k0 - 1], t[k1 - 1]]
  Vec3<double> gyro_rate = Vec3<double>::Zero();  // means over the untrimmed rest stretch
  Vec3<double> acc_rate = Vec3<double>::Zero();

  // Split by a knock from the static before it (Knock::kSplit): the
  // interruption of the rest between them.
  bool knock_before = false;
  double knock_t0 = 0.0, knock_t1 = 0.0;

  Vec3<double> up() const { return acc_rate.normalized(); }
};

// The rest stretches of the log, trimmed, at least min_static_s long.
std::vector<FoundStatic> FindStatics(const ImuLog& log, const Analysis& a, const SegmentationOptions& o,
                                     SegmentationSummary* summary) {
  const std::vector<Window>& w = a.windows;
  const size_t n = w.size();
  const Thresholds& thr = a.thr;
  auto same_mean = [&](size_t j, size_t k) {
    const double scale = ChangeScale(w[j], w[k], a.n_win);
    return (w[k].gyro_rate() - w[j].gyro_rate()).norm() <= thr.gyro_change * scale &&
           (w[k].acc_rate() - w[j].acc_rate()).norm() <= thr.acc_change * scale;
  };
  // Steady: quiet inside, and the same mean as its neighbours.
  std::vector<char> steady(n, 0);
  for (size_t j = 0; j < n; ++j) {
    steady[j] = w[j].gyro_scatter <= thr.gyro_scatter && w[j].acc_scatter <= thr.acc_scatter &&
                (j == 0 || w[j].after_gap || same_mean(j - 1, j)) &&
                (j + 1 == n || w[j + 1].after_gap || same_mean(j, j + 1));
  }
  // The rest level of the gyros to start from: per-axis median of the steady windows.
  Vec3<double> level = Vec3<double>::Zero();
  {
    std::vector<double> buf;
    buf.reserve(n);
    for (int axis = 0; axis < 3; ++axis) {
      buf.clear();
      for (size_t j = 0; j < n; ++j) {
        if (steady[j]) buf.push_back(w[j].gyro_rate()[axis]);
      }
      if (buf.empty()) return {};
      level[axis] = Quantile(&buf, 0.5);
    }
  }

  std::vector<FoundStatic> out;
  const double trim = o.settle_trim_s;
  // A run of rest windows [w0, w1) and its sums (knocks merged into it by
  // Knock::kDownweight are left out of the sums).
  struct Run {
    size_t w0 = 0, w1 = 0;
    Vec3<double> dtheta = Vec3<double>::Zero(), dv = Vec3<double>::Zero();
    double dt = 0.0;
    bool knock_before = false;  // a knock separates it from the run before
  };
  auto t_begin_of = [&](size_t w0) { return log.t[w[w0].i0 - 1]; };
  auto t_end_of = [&](size_t w1) { return log.t[w[w1 - 1].i1 - 1]; };
  auto close = [&](const Run& r) {
    const double t_begin = t_begin_of(r.w0), t_end = t_end_of(r.w1);
    const size_t k0 =
        static_cast<size_t>(std::lower_bound(log.t.begin(), log.t.end(), t_begin + trim) - log.t.begin()) + 1;
    const size_t k1 =
        static_cast<size_t>(std::upper_bound(log.t.begin(), log.t.end(), t_end - trim) - log.t.begin());
    if (k1 < k0 + 2 || log.t[k1 - 1] - log.t[k0 - 1] < o.min_static_s) return false;
    FoundStatic s;
    s.k0 = k0;
    s.k1 = k1;
    s.t0 = log.t[k0 - 1];
    s.t1 = log.t[k1 - 1];
    s.gyro_rate = r.dtheta / r.dt;
    s.acc_rate = r.dv / r.dt;
    out.push_back(s);
    summary->static_s += s.t1 - s.t0;
    summary->trimmed_s += (t_end - t_begin) - (s.t1 - s.t0);
    return true;
  };
  // Runs of rest windows; the rest level follows the current run.
  std::vector<Run> runs;
  bool open = false;
  Run run;
  for (size_t j = 0; j < n; ++j) {
    const double scale = std::sqrt(static_cast<double>(a.n_win) / static_cast<double>(w[j].samples()));
    const bool rest = steady[j] && (w[j].gyro_rate() - level).norm() <= thr.gyro_change * scale;
    if (open && (!rest || w[j].after_gap)) {
      run.w1 = j;
      runs.push_back(run);
      open = false;
    }
    if (!rest) continue;
    if (!open) {
      open = true;
      run = Run{};
      run.w0 = j;
    }
    run.dtheta += w[j].dtheta;
    run.dv += w[j].dv;
    run.dt += w[j].dt_s;
    level = run.dtheta / run.dt;
  }
  if (open) {
    run.w1 = n;
    runs.push_back(run);
  }
  // A knock: a short interruption (no long gap) between two runs at the
  // same level, the change allowed between two windows' means.
  auto knock = [&](const Run& x, const Run& y) {
    if (t_begin_of(y.w0) - t_end_of(x.w1) > o.max_knock_s) return false;
    for (size_t j = x.w1; j <= y.w0; ++j) {
      if (w[j].after_gap) return false;
    }
    return (y.dtheta / y.dt - x.dtheta / x.dt).norm() <= thr.gyro_change &&
           (y.dv / y.dt - x.dv / x.dt).norm() <= thr.acc_change;
  };
  std::vector<Run> merged;
  for (const Run& r : runs) {
    if (merged.empty() || !knock(merged.back(), r)) {
      merged.push_back(r);
      continue;
    }
    const std::string when = Times(t_end_of(merged.back().w1), t_begin_of(r.w0));
    if (o.knock == SegmentationOptions::Knock::kDownweight) {
      Run& m = merged.back();
      m.w1 = r.w1;
      m.dtheta += r.dtheta;
      m.dv += r.dv;
      m.dt += r.dt;
      summary->notes.push_back("a knock at " + when +
                               " inside a static: the static kept whole, the knock left out of its mean "
                               "(--knock downweight)");
    } else {
      merged.push_back(r);
      merged.back().knock_before = true;
      summary->notes.push_back("a knock at " + when + " split a static in two (--knock split)");
    }
  }
  bool knock_pending = false;  // the run before, split from this one, was dropped
  for (size_t k = 0; k < merged.size(); ++k) {
    const bool kept = close(merged[k]);
    if (kept && merged[k].knock_before && (k > 0 && !knock_pending)) {
      out.back().knock_before = true;
      out.back().knock_t0 = t_end_of(merged[k - 1].w1);
      out.back().knock_t1 = t_begin_of(merged[k].w0);
    }
    knock_pending = !kept;
  }
  summary->statics = static_cast<int>(out.size());
  return out;
}

// Matches the statics found to the plan and builds its segments.
class PlanMatcher {
 public:
  PlanMatcher(const ImuLog& log, const Plan& plan, const std::vector<FoundStatic>& found,
              const Analysis& a, const SegmentationOptions& o, const std::string& imu_path)
      : log_(log), plan_(plan), found_(found), a_(a), o_(o), path_(imu_path) {}

  // The segments of the plan; throws InputError at a disagreement, with
  // rows() the rows matched before it and next_found() the first static
  // found not matched.
  Segments Match(SegmentationSummary* summary) {
    rows_.clear();
    size_t& f = next_;  // next static found
    f = 0;
    int prev = -1;      // the static found for the last static step
    for (size_t i = 0; i < plan_.steps.size(); ++i) {
      const Step& st = plan_.steps[i];
      if (!st.is_static()) continue;
      if (f >= found_.size()) {
        throw InputError(path_, 0,
                         "step '" + st.id + "': no static left for it in the log (" +
                             std::to_string(found_.size()) + " statics found, the last at " +
                             Times(found_.back().t0, found_.back().t1) + "; the plan has " + std::to_string(plan_.StaticIndices().size()) + ")");
      }
      // A static split by knocks (Knock::kSplit): its longest part is the step's.
      size_t last = f, keep = f;
      while (last + 1 < found_.size() && found_[last + 1].knock_before) ++last;
      for (size_t k = f + 1; k <= last; ++k) {
        if (found_[k].t1 - found_[k].t0 > found_[keep].t1 - found_[keep].t0) keep = k;
      }
      const bool turn_before = i > 0 && !plan_.steps[i - 1].is_static();
      if (turn_before) {
        CHECK_GE(prev, 0) << "plan not validated: rotation '" << plan_.steps[i - 1].id << "' first";
        CheckTurn(i - 1, static_cast<size_t>(prev), keep);
        const Step& turn = plan_.steps[i - 1];
        rows_.push_back({turn.id, found_[prev].t1, found_[keep].t0, 0});
        ++summary->turns;
      } else if (!UpMatches(found_[keep], st)) {
        DiagnoseExtraOrMissing(i, prev, last);
      }
      CheckUp(found_[keep], st);
      rows_.push_back({st.id, found_[keep].t0, found_[keep].t1, 0});
      if (last > f) {
        const bool turn_after = i + 1 < plan_.steps.size() && !plan_.steps[i + 1].is_static();
        const bool rest_joins = (keep > f && turn_before) || (keep < last && turn_after);
        summary->notes.push_back("step '" + st.id + "': a knock split its static; its longest part (" +
                                 Times(found_[keep].t0, found_[keep].t1) + ") is used, the rest " +
                                 (rest_joins ? "joins the rotation next to it" : "is not used") +
                                 " (--knock downweight keeps the static whole, the knock left out)");
      }
      prev = static_cast<int>(keep);
      f = last + 1;
    }
    if (f < found_.size()) {
      const FoundStatic& extra = found_[f];
      throw InputError(path_, LineAt(extra.k0),
                       "an extra move in the log at " + Times(found_[f - 1].t1, extra.t0) +
                           " after the last step '" + plan_.steps.back().id + "': " +
                           std::to_string(found_.size() - f) + " more static(s), the first at " +
                           Times(extra.t0, extra.t1) + " with up " + Direction(extra.up()));
    }
    Segments out;
    out.rows = rows_;
    return out;
  }

  const std::vector<Segment>& rows() const { return rows_; }
  size_t next_found() const { return next_; }

 private:
  int LineAt(size_t k) const { return k < log_.line.size() ? log_.line[k] : 0; }

  double UpAngleRad(const FoundStatic& s, const Step& st) const {
    return std::acos(std::clamp(s.up().dot(st.up_b.normalized()), -1.0, 1.0));
  }
  bool UpMatches(const FoundStatic& s, const Step& st) const {
    return UpAngleRad(s, st) <= o_.up_tolerance_deg * kDegToRad;
  }

  void CheckUp(const FoundStatic& s, const Step& st) const {
    if (UpMatches(s, st)) return;
    throw InputError(path_, LineAt(s.k0),
                     "step '" + st.id + "': the static at " + Times(s.t0, s.t1) + " has up " +
                         Direction(s.up()) + " in instrument axes, " + Fixed(UpAngleRad(s, st) * kRadToDeg, 1) +
                         " deg from the programmed " + Direction(st.up_b.normalized()) + " (tolerance " +
                         Fixed(o_.up_tolerance_deg, 1) + " deg)");
  }

  // Time span of the move into found static f.
  std::string MoveInto(int prev, size_t f) const {
    return Times(prev < 0 ? log_.t.front() : found_[prev].t1, found_[f].t0);
  }

  // A set-up static whose up does not match: throws when the log has an
  // extra static there or lacks the step (else the up is simply wrong).
  void DiagnoseExtraOrMissing(size_t step, int prev, size_t f) const {
    const Step& st = plan_.steps[step];
    const FoundStatic& s = found_[f];
    const std::string after = prev < 0 ? "" : " after step '" + plan_.steps[PrevStatic(step)].id + "'";
    if (f + 1 < found_.size() && UpMatches(found_[f + 1], st)) {
      const std::string extra = prev < 0 ? "an extra static at the start of the log"
                                         : "an extra move in the log at " + MoveInto(prev, f) + after;
      throw InputError(path_, LineAt(s.k0),
                       "step '" + st.id + "': " + extra + ": the static " + (prev < 0 ? "" : "after it ") + "(" +
                           Times(s.t0, s.t1) + ", up " + Direction(s.up()) +
                           ") is not in the plan; the next static (" + Times(found_[f + 1].t0, found_[f + 1].t1) +
                           ") matches '" + st.id + "'");
    }
    size_t next = step + 1;
    while (next < plan_.steps.size() && !plan_.steps[next].is_static()) ++next;
    if (next < plan_.steps.size() && UpMatches(s, plan_.steps[next])) {
      throw InputError(path_, LineAt(s.k0),
                       "step '" + st.id + "' (up " + Direction(st.up_b.normalized()) +
                           ") is missing from the log: the static at " + Times(s.t0, s.t1) + after +
                           " has up " + Direction(s.up()) + ", that of the next step '" +
                           plan_.steps[next].id + "'");
    }
  }

  // The static step before step (there is one).
  size_t PrevStatic(size_t step) const {
    size_t k = step - 1;
    while (!plan_.steps[k].is_static()) --k;
    return k;
  }

  // Turn the gyros integrate from the end of static `before` to the start
  // of static `after`, the rest level of `before` removed, written in n
  // with the attitude l_before.
  Mat3<double> MeasuredTurn(size_t before, size_t after, const Mat3<double>& l_before,
                            const std::string& id) const {
    StrapdownIntegrator<double> integrator;
    const FoundStatic& b = found_[before];
    for (size_t k = b.k1; k < found_[after].k0; ++k) {
      const double dt = log_.t[k] - log_.t[k - 1];
      // A short gap is crossed (the measurements bridge it, or refuse it
      // for increments); a long one stops the turn.
      if (dt > a_.gap_limit_s && LongGap(dt, a_.median_dt_s, o_.max_gap_samples)) {
        throw InputError(path_, LineAt(k),
                         "rotation '" + id + "': time gap of " + Fixed(dt, 6) + " s (" +
                             std::to_string(MissingSamples(dt, a_.median_dt_s)) + " missing samples) inside the turn at t = " +
                             Fixed(log_.t[k], 3) + " s");
      }
      Vec3<double> dth, dv;
      log_.Increment(k, &dth, &dv);
      integrator.Add(dth - b.gyro_rate * dt, dt);
    }
    return l_before * integrator.body() * l_before.transpose();
  }

  // The axis and angle differences between a measured turn (rotation
  // vector v in n, |v| <= pi) and a programmed turn of angle_rad about
  // unit_axis, for the closer of the two ways of writing the measured one,
  // (a, t) and (-a, 2 pi - t).
  struct TurnOff {
    double axis_rad = 0.0, angle_rad = 0.0;
    double worst() const { return std::max(axis_rad, angle_rad); }
  };
  static TurnOff CompareTurn(const Vec3<double>& v, const Vec3<double>& unit_axis, double angle_rad) {
    const Vec3<double> axis = angle_rad < 0.0 ? Vec3<double>(-unit_axis) : unit_axis;
    const double angle = std::abs(angle_rad);
    const double t = v.norm();
    if (!(t > 1e-12)) return {0.0, angle};
    const double axis_off = std::acos(std::clamp(v.dot(axis) / t, -1.0, 1.0));
    const TurnOff direct{axis_off, std::abs(t - angle)};
    const TurnOff other{kPi - axis_off, std::abs(2.0 * kPi - t - angle)};
    return direct.worst() <= other.worst() ? direct : other;
  }

  // The turn from static `before` to static `after`, in n with the
  // programmed attitude of the static before levelled by its measured up
  // (the set-up's tilt error then stays out of the turn axis; its azimuth
  // error remains), against the programmed turn: axis and angle each
  // within turn_tolerance_deg.
  void CheckTurn(size_t turn_step, size_t before, size_t after) const {
    const Step& turn = plan_.steps[turn_step];
    const Step& from = plan_.steps[turn_step - 1];
    const FoundStatic& b = found_[before];
    const FoundStatic& s = found_[after];
    const Mat3<double> l = AttitudeFromUpNorth(b.up(), from.north_b);
    const Vec3<double> axis = GeoUnit(turn.axis);
    const double tol = o_.turn_tolerance_deg * kDegToRad;
    const Vec3<double> v = LogSO3(MeasuredTurn(before, after, l, turn.id));
    const TurnOff off = CompareTurn(v, axis, turn.angle_rad);
    if (off.worst() <= tol) return;
    const std::string where = "rotation '" + turn.id + "' at " + Times(b.t1, s.t0);
    const std::string programmed = Fixed(turn.angle_rad * kRadToDeg, 1) + " deg about " + GeoAxisName(turn.axis);
    if (std::abs(std::remainder(turn.angle_rad, 2.0 * kPi)) < kPi - tol &&
        CompareTurn(v, axis, -turn.angle_rad).worst() <= tol) {
      throw InputError(path_, LineAt(b.k1),
                       where + ": the turn went the wrong way: measured " + Fixed(v.dot(axis) * kRadToDeg, 1) +
                           " deg about " + GeoAxisName(turn.axis) + ", programmed " + programmed +
                           " (the sign of the angle is reversed)");
    }
    std::string hint;
    if (after + 1 < found_.size() &&
        CompareTurn(LogSO3(MeasuredTurn(before, after + 1, l, turn.id)), axis, turn.angle_rad).worst() <= tol) {
      hint = "; turning on through the rest at " + Times(s.t0, s.t1) + " to the static at " +
             Times(found_[after + 1].t0, found_[after + 1].t1) +
             " completes the programmed turn: an extra stop inside the turn?";
    }
    throw InputError(path_, LineAt(b.k1),
                     where + " (from step '" + from.id + "'): measured a turn of " + Fixed(v.norm() * kRadToDeg, 1) +
                         " deg about " + Direction(v.normalized()) + " (N, U, E), programmed " + programmed +
                         ": the axis is " + Fixed(off.axis_rad * kRadToDeg, 1) + " deg off, the angle " +
                         Fixed(off.angle_rad * kRadToDeg, 1) + " deg (tolerance " +
                         Fixed(o_.turn_tolerance_deg, 1) + " deg)" + hint);
  }

  const ImuLog& log_;
  const Plan& plan_;
  const std::vector<FoundStatic>& found_;
  const Analysis& a_;
  const SegmentationOptions& o_;
  const std::string& path_;
  std::vector<Segment> rows_;
  size_t next_ = 0;
};

}  // namespace

FoundSegments FindSegmentsOrDisagreement(const ImuLog& log, const Plan* plan, const SegmentationOptions& options,
                                         const std::string& imu_path, SegmentationSummary* summary) {
  SegmentationSummary local;
  SegmentationSummary* sum = summary != nullptr ? summary : &local;
  *sum = SegmentationSummary{};
  const Analysis a = Analyze(log, options, imu_path);
  sum->windows = static_cast<int>(a.windows.size());
  sum->window_s = static_cast<double>(a.n_win) * a.median_dt_s;
  sum->quiet = a.quiet;
  const std::vector<FoundStatic> found = FindStatics(log, a, options, sum);
  if (found.empty()) {
    throw InputError(imu_path, 0,
                     "no static found in the samples (no rest of " + Fixed(options.min_static_s, 1) +
                         " s after trimming " + Fixed(options.settle_trim_s, 1) + " s at each edge)");
  }
  FoundSegments out;
  if (plan == nullptr) {
    for (size_t i = 0; i < found.size(); ++i) {
      char id[32];
      std::snprintf(id, sizeof(id), "H%02zu", i + 1);
      out.segments.rows.push_back({id, found[i].t0, found[i].t1, 0});
    }
    out.matched_rows = out.segments.rows.size();
    return out;
  }
  PlanMatcher matcher(log, *plan, found, a, options, imu_path);
  try {
    out.segments = matcher.Match(sum);
    out.matched_rows = out.segments.rows.size();
    return out;
  } catch (const InputError& e) {
    out.disagreement = e.what();
  }
  // What was found: the rows matched, then every static not matched.
  out.segments.rows = matcher.rows();
  out.matched_rows = out.segments.rows.size();
  out.segments.comment =
      "simucal segment: the log and plan.yaml DISAGREE (marked below): " + out.disagreement +
      "\nRows up to the mark are matched to the plan. After it, each static found in the log is a row foundNN "
      "(NN its number among the " + std::to_string(found.size()) + " statics found): rename each to its plan "
      "step, add the rotations between them (a rotation from the t_end of the static before it to the t_start "
      "of the one after it), delete what is not in the plan, and save the file as segments.csv.";
  for (size_t k = matcher.next_found(); k < found.size(); ++k) {
    char id[32];
    std::snprintf(id, sizeof(id), "found%02zu", k + 1);
    out.segments.rows.push_back({id, found[k].t0, found[k].t1, 0});
  }
  const std::string mark = "DISAGREES WITH plan.yaml from here: " + out.disagreement;
  if (out.segments.rows.size() > out.matched_rows) {
    out.segments.rows[out.matched_rows].comment = mark;
  } else {
    out.segments.trailing_comment = mark;
  }
  return out;
}

Segments FindSegments(const ImuLog& log, const Plan* plan, const SegmentationOptions& options,
                      const std::string& imu_path, SegmentationSummary* summary) {
  FoundSegments found = FindSegmentsOrDisagreement(log, plan, options, imu_path, summary);
  if (!found.disagreement.empty()) throw InputError(found.disagreement);
  return std::move(found.segments);
}

namespace {

// A stretch of consecutive windows inside a static's interval off its own
// level (the per-axis median of its window means) or scattering more than
// rest does.
struct MotionStretch {
  double t0 = 0.0, t1 = 0.0;          // from the first window's start to the last one's end
  double first_t0 = 0.0, first_t1 = 0.0;  // the first window
  std::string why;                    // of the first window
};

// A static's own level along it, per axis: the line through the medians
// of its first and second halves of windows, placed at the halves' middle
// windows, so that a slow drift is not taken for motion while a knock (a
// few windows) stays off it. A thermal ramp moves the biases and scale
// factors within a static: MEMS at 20 degC/min, 3.3 degC over a 10 s
// static, moved the specific force by 0.028 m/s^2 from one end to the other
// against a threshold of 0.024 off a flat level. A static's mean is the
// line's value at its middle, as the thermal model takes it (the static's
// mean temperature). With fewer than four windows: flat, the median.
struct Level {
  Vec3<double> mid = Vec3<double>::Zero(), slope = Vec3<double>::Zero();
  double t_mid = 0.0;
  Vec3<double> At(double t) const { return mid + slope * (t - t_mid); }
};

template <typename CenterT, typename Value>
Level LevelOf(const std::vector<Window>& windows, const CenterT& center_t, const Value& value,
              std::vector<double>* buf) {
  Level out;
  const size_t n = windows.size();
  const auto median = [&](size_t b, size_t e, int axis) {
    buf->clear();
    for (size_t k = b; k < e; ++k) buf->push_back(value(windows[k])[axis]);
    return Quantile(buf, 0.5);
  };
  if (n < 4) {
    for (int axis = 0; axis < 3; ++axis) out.mid[axis] = median(0, n, axis);
    return out;
  }
  const size_t half = n / 2;
  const double t1 = center_t(windows[half / 2]), t2 = center_t(windows[half + (n - half) / 2]);
  out.t_mid = 0.5 * (t1 + t2);
  for (int axis = 0; axis < 3; ++axis) {
    const double m1 = median(0, half, axis), m2 = median(half, n, axis);
    out.mid[axis] = 0.5 * (m1 + m2);
    if (t2 > t1) out.slope[axis] = (m2 - m1) / (t2 - t1);
  }
  return out;
}

std::vector<MotionStretch> MotionInside(const ImuLog& log, const Analysis& a, const SegmentationOptions& o,
                                        double t_start, double t_end) {
  const Thresholds& thr = a.thr;
  std::vector<Window> windows;
  std::vector<double> buf;
  const size_t b = static_cast<size_t>(std::upper_bound(log.t.begin(), log.t.end(), t_start) - log.t.begin());
  const size_t e = static_cast<size_t>(std::upper_bound(log.t.begin(), log.t.end(), t_end) - log.t.begin());
  CutWindows(log, b, e, a.n_win, a.gap_limit_s, a.median_dt_s, o.max_gap_samples, &windows);
  std::vector<MotionStretch> out;
  if (windows.empty()) return out;
  const auto center_t = [&](const Window& w) { return 0.5 * (log.t[w.i0] + log.t[w.i1 - 1]); };
  const Level gyro_level = LevelOf(windows, center_t, [](const Window& w) { return w.gyro_rate(); }, &buf);
  const Level acc_level = LevelOf(windows, center_t, [](const Window& w) { return w.acc_rate(); }, &buf);
  bool open = false;
  for (const Window& w : windows) {
    const double scale = std::sqrt(static_cast<double>(a.n_win) / static_cast<double>(w.samples()));
    const double gyro_off = (w.gyro_rate() - gyro_level.At(center_t(w))).norm();
    const double acc_off = (w.acc_rate() - acc_level.At(center_t(w))).norm();
    std::string why;
    if (gyro_off > thr.gyro_change * scale) {
      why = "the rotation rate is off the static's level by " + General(gyro_off) + " (threshold " +
            General(thr.gyro_change * scale) + ")";
    } else if (acc_off > thr.acc_change * scale) {
      why = "the specific force is off the static's level by " + General(acc_off) + " (threshold " +
            General(thr.acc_change * scale) + ")";
    } else if (w.gyro_scatter > thr.gyro_scatter) {
      why = "the gyro samples scatter by " + General(w.gyro_scatter) + " (threshold " +
            General(thr.gyro_scatter) + ")";
    } else if (w.acc_scatter > thr.acc_scatter) {
      why = "the accelerometer samples scatter by " + General(w.acc_scatter) + " (threshold " +
            General(thr.acc_scatter) + ")";
    } else {
      open = false;
      continue;
    }
    const double w0 = log.t[w.i0 - 1], w1 = log.t[w.i1 - 1];
    if (open && !w.after_gap) {
      out.back().t1 = w1;
      continue;
    }
    open = true;
    out.push_back({w0, w1, w0, w1, why});
  }
  return out;
}

// The static rows of segments: the plan's static steps, or every row.
std::vector<const Segment*> StaticRows(const Segments& segments, const Plan* plan, const std::string& path) {
  std::vector<const Segment*> out;
  if (plan == nullptr) {
    for (const Segment& row : segments.rows) out.push_back(&row);
    return out;
  }
  for (const Step& st : plan->steps) {
    if (!st.is_static()) continue;
    const Segment* seg = segments.Find(st.id);
    if (seg == nullptr) throw InputError(path, 0, "plan step '" + st.id + "' has no row");
    out.push_back(seg);
  }
  return out;
}

}  // namespace

std::vector<KnockFound> FindKnocks(const ImuLog& log, const Segments& segments, const Plan* plan,
                                   const SegmentationOptions& options, const std::string& imu_path) {
  const Analysis a = Analyze(log, options, imu_path);
  std::vector<KnockFound> out;
  for (const Segment* seg : StaticRows(segments, plan, imu_path)) {
    for (const MotionStretch& m : MotionInside(log, a, options, seg->t_start, seg->t_end)) {
      if (m.t1 - m.t0 > options.max_knock_s) continue;
      out.push_back({seg->step, m.t0 - options.settle_trim_s, m.t1 + options.settle_trim_s,
                     "static '" + seg->step + "': a knock at " + Times(m.t0, m.t1) + " (" + m.why +
                         ") is left out of its mean with " + Fixed(options.settle_trim_s, 1) +
                         " s of settling on each side (--knock downweight)"});
    }
  }
  return out;
}

void CheckGivenSegments(const ImuLog& log, const Segments& given, const Plan* plan,
                        const SegmentationOptions& options, const std::string& segments_path) {
  const Analysis a = Analyze(log, options, segments_path);
  for (const Segment* seg : StaticRows(given, plan, segments_path)) {
    for (const MotionStretch& m : MotionInside(log, a, options, seg->t_start, seg->t_end)) {
      const bool short_motion = m.t1 - m.t0 <= options.max_knock_s;
      if (short_motion && options.knock == SegmentationOptions::Knock::kDownweight) continue;
      throw InputError(segments_path, seg->line,
                       "static '" + seg->step + "' (" + Times(seg->t_start, seg->t_end) + "): the unit moves at " +
                           Times(m.first_t0, m.first_t1) + ": " + m.why +
                           "; a static's samples are averaged, so it must hold no motion" +
                           (short_motion ? " (a knock, rest again at the same level within --seg_max_knock_s? "
                                           "--knock downweight leaves it out of the mean)"
                           : plan == nullptr ? " (a turn mistaken for a static?)"
                                             : ""));
    }
  }
}

}  // namespace simucal
