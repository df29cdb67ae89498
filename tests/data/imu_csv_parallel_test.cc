// The parallel reader of imu.csv (issue 18) against the sequential one
// (StreamImuCsv reads every file with it): the same samples and line
// numbers, bit for bit, for any thread count and wherever the chunks cut
// the text, and the same message for a faulty file. Also the exact
// shortcuts beside it: MedianDt's counting and ParseNumber's fast_float.
#include <unistd.h>

#include <charconv>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "src/base/huge_page_allocator.h"
#include "src/base/statistics.h"
#include "src/data/io/campaign_io.h"
#include "src/data/io/file_util.h"
#include "src/data/measurements.h"
#include "src/sim/simulator.h"
#include "tests/input_error.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using testing_errors::ErrorOf;

class ImuCsvParallelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/simucal_csv_parallel_test_" + std::to_string(::getpid());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) const {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  std::string dir_;
};

// The sequential parser's samples (StreamImuCsv never takes the parallel route).
ImuLog Sequential(const std::string& path, OutputKind kind) {
  ImuLog log;
  log.kind = kind;
  StreamImuCsv(path, kind, [&](const ImuBlock& b) {
    log.t.insert(log.t.end(), b.t, b.t + b.size);
    log.v.insert(log.v.end(), b.v, b.v + b.size);
    log.line.insert(log.line.end(), b.line, b.line + b.size);
    return true;
  });
  return log;
}

void ExpectSameLog(const ImuLog& a, const ImuLog& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.t[i], b.t[i]) << i;  // bit for bit: the same double
    ASSERT_EQ(a.v[i], b.v[i]) << i;
    ASSERT_EQ(a.line[i], b.line[i]) << i;
  }
}

// The chunked parser on `threads` threads gives the sequential parser's log,
// or its error message.
void ExpectSameAsSequential(const std::string& path, int threads) {
  std::string want_error;
  ImuLog want;
  try {
    want = Sequential(path, OutputKind::kIncrement);
  } catch (const InputError& e) {
    want_error = e.what();
  }
  if (want_error.empty()) {
    ExpectSameLog(ReadImuCsv(path, OutputKind::kIncrement, threads), want);
  } else {
    EXPECT_EQ(ErrorOf([&] { ReadImuCsv(path, OutputKind::kIncrement, threads); }), want_error);
  }
}

// A log of n samples with what real files hold: numbers of every length
// and exponent, negative zero, comment and blank lines, CRLF line ends and
// an extra column; long enough for several 256 KiB chunks.
std::string MessyLog(size_t n, unsigned seed, bool extra_column) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_int_distribution<int> pick(0, 99);
  std::string s = "# a comment before the header\n\n";
  s += extra_column ? "t,dthx,dthy,dthz,status,dvx,dvy,dvz\r\n" : "t,dthx,dthy,dthz,dvx,dvy,dvz\n";
  char buf[64];
  for (size_t i = 0; i < n; ++i) {
    const int r = pick(rng);
    if (r == 0) s += "# a comment line, with, commas\n";
    if (r == 1) s += "\n";
    if (r == 2) s += "   \t\r\n";
    if (r == 3) s += "  # an indented comment\n";
    std::snprintf(buf, sizeof(buf), "%.6f", 0.01 * static_cast<double>(i));
    s += buf;
    for (int k = 0; k < 6; ++k) {
      if (extra_column && k == 3) s += ",25.5";
      const double x = normal(rng) * std::pow(10.0, pick(rng) % 12 - 8);
      const int style = pick(rng) % 5;
      if (style == 0) std::snprintf(buf, sizeof(buf), ",%.17g", x);
      if (style == 1) std::snprintf(buf, sizeof(buf), ",%.12g", x);
      if (style == 2) std::snprintf(buf, sizeof(buf), ",%.3e", x);
      if (style == 3) std::snprintf(buf, sizeof(buf), ",%s", pick(rng) < 50 ? "0" : "-0.0");
      if (style == 4) std::snprintf(buf, sizeof(buf), ",%.9f", x);
      s += buf;
    }
    s += pick(rng) < 10 ? "\r\n" : "\n";
  }
  return s;
}

TEST_F(ImuCsvParallelTest, SameSamplesAsTheSequentialParser) {
  for (bool extra : {false, true}) {
    // 30 000 samples are about 3 MB: a dozen chunks, cut mid-line and
    // mid-number; the last line without its line end.
    std::string text = MessyLog(30000, extra ? 7 : 3, extra);
    text.pop_back();
    const std::string path = Write(extra ? "extra.csv" : "plain.csv", text);
    const ImuLog want = Sequential(path, OutputKind::kIncrement);
    ASSERT_EQ(want.size(), 30000u);
    for (int threads : {1, 2, 3, 8}) {
      SCOPED_TRACE(threads);
      ExpectSameLog(ReadImuCsv(path, OutputKind::kIncrement, threads), want);
    }
  }
}

TEST_F(ImuCsvParallelTest, SameMessageForAFaultDeepInTheFile) {
  const std::string clean = MessyLog(30000, 5, false);
  // Each fault after about 2 MB, in a later chunk than the first.
  const size_t at = clean.find('\n', 2000000) + 1;
  const std::vector<std::string> faults = {
      "1e999,0,0,0,0,0,0\n",           // out of range
      "299.5,1,2,3,4,5\n",             // a field short
      "299.5,1,2,3,4,5,6,7\n",         // a field too many
      "299.5, 1,2,3,4,5,6\n",          // a blank inside (accepted: the sequential parser trims)
      "0.5,1,2,3,4,5,6\n",             // time going back
      "299.5,1,2,x,4,5,6\n",           // not a number
      "299.5,+1,2,3,4,5,1e-400\n",     // a sign the fast path leaves, and an underflow
      "299.5,nan,2,3,4,5,6\n",         // not finite
  };
  for (const std::string& fault : faults) {
    SCOPED_TRACE(fault);
    const std::string path = Write("fault.csv", clean.substr(0, at) + fault + clean.substr(at));
    for (int threads : {1, 2, 4}) ExpectSameAsSequential(path, threads);
  }
}

TEST_F(ImuCsvParallelTest, SmallAndDegenerateFiles) {
  // Header only, one sample, a header without a line end, a file of
  // comments: the sequential parser's messages.
  for (const std::string& text :
       {std::string("t,dthx,dthy,dthz,dvx,dvy,dvz\n"), std::string("t,dthx,dthy,dthz,dvx,dvy,dvz\n0,1,2,3,4,5,6\n"),
        std::string("t,dthx,dthy,dthz,dvx,dvy,dvz"), std::string("# nothing\n\n"), std::string(""),
        std::string("\xEF\xBB\xBFt,dthx,dthy,dthz,dvx,dvy,dvz\n0,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n"),
        std::string("t;dthx;dthy\n0;1;2\n")}) {
    SCOPED_TRACE(text);
    const std::string path = Write("small.csv", text);
    ExpectSameAsSequential(path, 2);
  }
}

// MedianDt counts the distinct intervals instead of sorting them: the same
// element as Median over all of them, with few distinct values (a rate
// with rounding and gaps) and with many (jitter).
TEST(MedianDtTest, SameAsTheMedianOfAllIntervals) {
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> pick(0, 999);
  for (int jitter : {0, 1}) {
    for (size_t n : {2u, 3u, 10u, 1001u, 50000u}) {
      ImuLog log;
      double t = 0.0;
      for (size_t i = 0; i < n; ++i) {
        const int r = pick(rng);
        t += r < 3 ? 0.05 : (jitter ? 0.01 * (1.0 + 1e-3 * (r - 500) / 500.0) : 0.01);
        log.t.push_back(std::round(t * 1e6) / 1e6);  // printed to the microsecond
        log.v.push_back({});
        log.line.push_back(static_cast<int>(i));
      }
      std::vector<double> dt;
      for (size_t i = 1; i < n; ++i) dt.push_back(log.t[i] - log.t[i - 1]);
      SCOPED_TRACE(n);
      EXPECT_EQ(MedianDt(log), Median(dt));
    }
  }
}

// ParseNumber's fast_float against std::from_chars over numbers in the
// forms logs use, of every magnitude.
TEST(ParseNumberTest, FastFloatAgreesWithFromChars) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> mantissa(-10.0, 10.0);
  std::uniform_int_distribution<int> exponent(-320, 308), near(-30, 30);
  const char* formats[] = {"%.17g", "%.6e", "%.12g", "%.3f", "%.9f", "%g", "%.0f", "%.19g", "%.20e"};
  char buf[400];
  for (int i = 0; i < 90000; ++i) {
    const double x = mantissa(rng) * std::pow(10.0, i % 3 ? near(rng) : exponent(rng));
    std::snprintf(buf, sizeof(buf), formats[i % 9], x);
    double fast = 0.0, want = 0.0;
    const NumberStatus status = ParseNumber(buf, &fast);
    const std::from_chars_result r = std::from_chars(buf, buf + std::strlen(buf), want);
    if (r.ec == std::errc() && std::isfinite(want)) {
      ASSERT_EQ(status, NumberStatus::kOk) << buf;
      ASSERT_EQ(std::signbit(fast), std::signbit(want)) << buf;
      ASSERT_EQ(fast, want) << buf;
    } else {
      ASSERT_NE(status, NumberStatus::kOk) << buf;
    }
  }
  double v = 0.0;
  EXPECT_EQ(ParseNumber("1e-400", &v), NumberStatus::kOutOfRange);  // fast_float says 0
  EXPECT_EQ(ParseNumber("-0", &v), NumberStatus::kOk);
  EXPECT_TRUE(std::signbit(v));
}

// CheckSaturation reads a step once for the six channels: the message is
// still the first channel's (in channel order) at its first saturated
// sample, also when a later channel saturates earlier in time.
TEST(SaturationTest, TheFirstChannelIsNamed) {
  SimulatorOptions o;
  o.static_s = 5.0;
  o.turn_s = 5.0;
  o.move_s = 2.0;
  o.rate_hz = 50.0;
  const SimulatedCampaign c = Simulate(o);
  const SimulatedRun& run = c.runs[0];
  const Segment* a5 = run.segments.Find("A5");
  ImuLog clipped = run.log;
  std::array<double, 6> top{};
  for (const auto& v : clipped.v) {
    for (int k = 0; k < 6; ++k) top[k] = std::max(top[k], v[k]);
  }
  // The y accelerometer (channel 4) flat at a new extreme from 1 s into A5,
  // the y gyro (channel 1) from 3 s: both for eight samples.
  for (const auto& [channel, from_s] : {std::pair<int, double>{4, 1.0}, {1, 3.0}}) {
    int n = 0;
    for (size_t i = 1; i < clipped.size() && n < 8; ++i) {
      if (clipped.t[i] > a5->t_start + from_s) clipped.v[i][channel] = top[channel] + 1.0, ++n;
    }
  }
  const std::string error = ErrorOf([&] { ExtractMeasurements(clipped, run.segments, c.plan, "imu.csv"); });
  EXPECT_NE(error.find("saturated samples in step 'A5': gyro y flat at"), std::string::npos) << error;
  const double t_expected = [&] {
    int n = 0;
    for (size_t i = 1; i < clipped.size(); ++i) {
      if (clipped.t[i] > a5->t_start + 3.0 && ++n == 5) return clipped.t[i];  // the 5th flat sample ends the run
    }
    return 0.0;
  }();
  char buf[64];
  std::snprintf(buf, sizeof(buf), "up to t = %.6f s", t_expected);
  EXPECT_NE(error.find(buf), std::string::npos) << error;
}

TEST(HugePageAllocatorTest, SmallAndLargeBlocks) {
  SampleVector<double> small(10, 1.0), large(size_t{3} << 20, 2.0);  // 80 B, 24 MiB
  EXPECT_EQ(reinterpret_cast<uintptr_t>(large.data()) % kHugePageBytes, 0u);
  large.resize(large.size() + 1, 3.0);  // grows: a new block, the old one freed
  EXPECT_EQ(large.back(), 3.0);
  EXPECT_EQ(large[12345], 2.0);
  SampleVector<double> copy = large;
  EXPECT_EQ(copy, large);
  EXPECT_EQ(small[9], 1.0);
}

}  // namespace
}  // namespace simucal
