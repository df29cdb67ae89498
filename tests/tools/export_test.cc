// simucal export: the Kalibr-style YAML loads with a YAML parser and holds
// REPORT.json's numbers to full precision; the matrix file, applied by
// hand, reproduces `simucal apply`.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "src/base/error.h"
#include "src/report/export.h"
#include "src/data/io/campaign_io.h"
#include "src/report/report.h"
#include "src/model/extended_model.h"
#include "src/model/sensor_model.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing_cli::Result;
using testing_cli::RunSimucal;

fs::path TempDir(const std::string& name) { return testing_cli::TempPath("simucal_export_test", name); }

// A joint calibration of a short simulated campaign (rate output, 50 Hz).
const fs::path& Calibrated() {
  static const fs::path dir = [] {
    const fs::path d = TempDir("campaign");
    Result r = RunSimucal("simulate --out " + d.string() +
                          " --runs 2 --seed 31 --static_s 10 --turn_s 5 --move_s 2 --rate_hz 50 --output rate");
    EXPECT_EQ(r.code, 0) << r.out;
    r = RunSimucal("calibrate --quiet --campaign " + d.string() + " --out " + (d / "report.json").string());
    EXPECT_EQ(r.code, 0) << r.out;
    return d;
  }();
  return dir;
}

Mat3<double> YamlMatrix(const YAML::Node& n) {
  Mat3<double> m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = n[r][c].as<double>();
  }
  return m;
}

TEST(ExportTest, KalibrYamlLoadsAndHoldsTheReportsNumbersExactly) {
  const fs::path yaml = TempDir("imu.yaml");
  const std::string report_path = (Calibrated() / "report.json").string();
  const Result r = RunSimucal("export --calibration " + report_path + " --run run02 --format kalibr --out " +
                              yaml.string() + " --gyro_random_walk 2e-6");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("accelerometer_random_walk"));  // warned: written .nan
  const YAML::Node y = YAML::LoadFile(yaml.string());
  const Report report = ReadReportJson(report_path);
  const RunReport& run = *report.FindRun("run02");
  // The 21 parameters and sigmas, to the last bit.
  for (int i = 0; i < kNumParams; ++i) {
    const YAML::Node p = y["simucal"]["parameters"][ParamTable()[i].name];
    EXPECT_EQ(p["value"].as<double>(), run.parameters[i].value) << ParamTable()[i].name;
    EXPECT_EQ(p["sigma"].as<double>(), *run.parameters[i].sigma) << ParamTable()[i].name;
  }
  const Params params = run.Values();
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(y["simucal"]["acc_bias_mps2"][k].as<double>(), params.acc.bias[k]);
    EXPECT_EQ(y["simucal"]["gyro_bias_radps"][k].as<double>(), params.gyro.bias[k]);
  }
  // Kalibr's keys: noise densities are the fit's white noise, SI.
  EXPECT_EQ(y["accelerometer_noise_density"].as<double>(), run.fit->vrw_mps_sqrt_s);
  EXPECT_EQ(y["gyroscope_noise_density"].as<double>(), run.fit->arw_rad_sqrt_s);
  EXPECT_TRUE(std::isnan(y["accelerometer_random_walk"].as<double>()));
  EXPECT_EQ(y["gyroscope_random_walk"].as<double>(), 2e-6);
  EXPECT_EQ(y["update_rate"].as<double>(), run.sample_rate_hz);
  EXPECT_NEAR(run.sample_rate_hz, 50.0, 1e-9);
  EXPECT_EQ(y["rostopic"].as<std::string>(), "/imu0");
  EXPECT_EQ(y["model"].as<std::string>(), "scale-misalignment");
  // Intrinsics: M_a is simucal's acc A (lower triangular); M_g C_gyro_i is
  // the gyro A with M_g lower triangular and C_gyro_i a rotation.
  const Mat3<double> ma = YamlMatrix(y["accelerometers"]["M"]);
  EXPECT_EQ(ma, SensorMatrix(params.acc));
  EXPECT_EQ(ma(0, 1), 0.0);
  EXPECT_EQ(ma(0, 2), 0.0);
  EXPECT_EQ(ma(1, 2), 0.0);
  const Mat3<double> mg = YamlMatrix(y["gyroscopes"]["M"]), c = YamlMatrix(y["gyroscopes"]["C_gyro_i"]);
  EXPECT_EQ(mg(0, 1), 0.0);
  EXPECT_EQ(mg(0, 2), 0.0);
  EXPECT_EQ(mg(1, 2), 0.0);
  EXPECT_LT((mg * c - SensorMatrix(params.gyro)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((c * c.transpose() - Mat3<double>::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(c.determinant(), 1.0, 1e-15);
  EXPECT_EQ(YamlMatrix(y["gyroscopes"]["A"]), Mat3<double>::Zero());
}

// The matrix file: name lines, each followed by its rows.
std::map<std::string, std::vector<std::vector<double>>> ReadMatrixFile(const fs::path& p) {
  std::map<std::string, std::vector<std::vector<double>>> out;
  std::ifstream in(p);
  std::string line, current;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (std::isalpha(static_cast<unsigned char>(line[0]))) {
      current = line;
      continue;
    }
    std::istringstream s(line);
    std::vector<double> row;
    for (double v; s >> v;) row.push_back(v);
    EXPECT_EQ(row.size(), current == "time_offset_s" ? 1u : 3u) << line;
    out[current].push_back(row);
  }
  return out;
}

TEST(ExportTest, MatrixFileAppliedByHandReproducesSimucalApply) {
  const fs::path dir = Calibrated();
  const fs::path file = TempDir("calibration.txt"), corrected = TempDir("corrected.csv");
  const std::string report = (dir / "report.json").string();
  Result r = RunSimucal("export --calibration " + report + " --run run01 --format matrix --out " + file.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string imu = (dir / "run01" / "imu.csv").string();
  r = RunSimucal("apply --calibration " + report + " --run run01 --in " + imu + " --out " + corrected.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto m = ReadMatrixFile(file);
  for (const char* key : {"gyro_A", "gyro_A_inv", "gyro_b_radps", "acc_A", "acc_A_inv", "acc_b_mps2"}) {
    ASSERT_EQ(m.count(key), 1u) << key;
  }
  auto mat = [&](const std::string& k) {
    Mat3<double> a;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) a(i, j) = m.at(k)[i][j];
    }
    return a;
  };
  auto vec = [&](const std::string& k) { return Vec3<double>(m.at(k)[0][0], m.at(k)[0][1], m.at(k)[0][2]); };
  EXPECT_LT((mat("gyro_A") * mat("gyro_A_inv") - Mat3<double>::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  const ImuLog raw = ReadImuCsv(imu, OutputKind::kRate);
  const ImuLog fixed = ReadImuCsv(corrected.string(), OutputKind::kRate);
  ASSERT_EQ(raw.size(), fixed.size());
  int checked = 0;
  for (size_t i = 1; i < raw.size(); i += raw.size() / 7) {
    const Vec3<double> g = mat("gyro_A_inv") * (Vec3<double>(raw.v[i][0], raw.v[i][1], raw.v[i][2]) - vec("gyro_b_radps"));
    const Vec3<double> a = mat("acc_A_inv") * (Vec3<double>(raw.v[i][3], raw.v[i][4], raw.v[i][5]) - vec("acc_b_mps2"));
    // apply writes 12 significant digits: half a unit of the last is at
    // most 5e-12 of the value.
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(g[k], fixed.v[i][k], 6e-12 * std::abs(g[k])) << "sample " << i;
      EXPECT_NEAR(a[k], fixed.v[i][3 + k], 6e-12 * std::abs(a[k])) << "sample " << i;
    }
    ++checked;
  }
  EXPECT_GE(checked, 7);
}

// A report with every extended term (issue 16): the Kalibr file models
// the same unit. Its gyro reading M_g C_gyro_i omega + A C_gyro_i f is
// simucal's A_g omega + G f to rounding; its accelerometer reading
// M_a (f + sum_k I_k s(r_k)) is simucal's to first order: they differ by
// misalignment (1e-3 here) times the size effect. rx_i is zero (both put
// the origin at accelerometer x'). The matrix file carries the terms.
TEST(ExportTest, KalibrAndMatrixFilesCarryTheExtendedTerms) {
  RunReport run;
  run.name = "run01";
  Params p;
  p.acc.bias << 1e-3, -2e-3, 5e-4;
  p.acc.scale << 2e-4, -1e-4, 3e-4;
  p.acc.misalign[kYX] = 1e-3;
  p.acc.misalign[kZX] = -5e-4;
  p.acc.misalign[kZY] = 8e-4;
  p.gyro.bias << 1e-5, 2e-5, -3e-5;
  p.gyro.scale << -3e-4, 1e-4, 2e-4;
  for (int i = 0; i < 6; ++i) p.gyro.misalign[i] = 1e-4 * (i + 1) * (i % 2 ? -1 : 1);
  run.SetValues(p);
  Extended e;
  for (int i = 0; i < 9; ++i) e.gyro_gsens(i / 3, i % 3) = 1e-5 * (i + 1);
  e.acc_k2 << 1e-5, -2e-5, 3e-5;
  e.acc_lever_m << 0.0, 0.0, 0.0, 0.01, -0.02, 0.005, -0.01, 0.015, 0.02;
  e.time_offset_s = 2e-3;
  e.modelled = kAllExtGroups;
  run.SetExtendedValues(e);
  const YAML::Node y = YAML::Load(KalibrImuYaml(run, "test", KalibrExportOptions{}, nullptr));
  EXPECT_EQ(y["model"].as<std::string>(), "scale-misalignment-size-effect");
  const Mat3<double> mg = YamlMatrix(y["gyroscopes"]["M"]), c = YamlMatrix(y["gyroscopes"]["C_gyro_i"]);
  const Mat3<double> a_g = YamlMatrix(y["gyroscopes"]["A"]), ma = YamlMatrix(y["accelerometers"]["M"]);
  Mat3<double> r;
  const char* keys[3] = {"rx_i", "ry_i", "rz_i"};
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = y["accelerometers"][keys[i]][k].as<double>();
  }
  EXPECT_EQ(r, e.acc_lever_m);
  const Vec3<double> omega(0.3, -0.5, 0.8), alpha(1.0, 2.0, -1.5), f(0.5, -1.2, 9.7);
  const Vec3<double> kalibr_gyro = mg * c * omega + a_g * c * f + p.gyro.bias;
  const Vec3<double> simucal_gyro = MeasureGyroExtended(p.gyro, e, omega, f);
  EXPECT_LT((kalibr_gyro - simucal_gyro).cwiseAbs().maxCoeff(), 1e-15);
  Extended no_k2 = e;  // Kalibr has no second-order scale
  no_k2.acc_k2.setZero();
  Vec3<double> size;
  for (int k = 0; k < 3; ++k) {
    const Vec3<double> rk = r.row(k).transpose();
    size[k] = (alpha.cross(rk) + omega.cross(omega.cross(rk)))[k];
  }
  const Vec3<double> kalibr_acc = ma * (f + size) + p.acc.bias;
  const Vec3<double> simucal_acc = MeasureAccExtended(p.acc, no_k2, Kinematics<double>{omega, alpha, f});
  EXPECT_LT((kalibr_acc - simucal_acc).cwiseAbs().maxCoeff(), 5e-3 * size.cwiseAbs().maxCoeff());
  EXPECT_EQ(y["simucal"]["extended"]["time_offset_s"]["value"].as<double>(), 2e-3);
  EXPECT_EQ(y["simucal"]["extended"]["acc_k2_z"]["value"].as<double>(), 3e-5);
  // The matrix file: the extended equation and every term.
  const fs::path matrix = TempDir("extended_matrix.txt");
  {
    std::ofstream out(matrix);
    out << CalibrationMatrixText(run, "test", nullptr);
  }
  std::ifstream in(matrix);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("y_gyro  = gyro_A omega + gyro_b + gyro_G f"));
  const auto m = ReadMatrixFile(matrix);
  EXPECT_EQ(m.at("gyro_G_radps_per_mps2")[2][1], e.gyro_gsens(2, 1));
  EXPECT_EQ(m.at("acc_k2_per_mps2")[0][1], e.acc_k2[1]);
  EXPECT_EQ(m.at("acc_lever_m")[1][0], e.acc_lever_m(1, 0));
  EXPECT_EQ(m.at("time_offset_s")[0][0], e.time_offset_s);
}

TEST(ExportTest, LowerTimesRotationFactorsExactlyAndRefusesAMirror) {
  Mat3<double> a;
  a << 1.001, 2e-4, -3e-4, 1e-4, 0.9995, 5e-5, -2e-4, 3e-4, 1.0002;
  Mat3<double> l, q;
  LowerTimesRotation(a, &l, &q);
  EXPECT_LT((l * q - a).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(l(0, 1), 0.0);
  EXPECT_EQ(l(0, 2), 0.0);
  EXPECT_EQ(l(1, 2), 0.0);
  for (int i = 0; i < 3; ++i) EXPECT_GT(l(i, i), 0.0);
  EXPECT_NEAR(q.determinant(), 1.0, 1e-15);
  Mat3<double> mirror = a;
  mirror.row(2) *= -1.0;
  EXPECT_THROW(LowerTimesRotation(mirror, &l, &q), InputError);
}

TEST(ExportTest, BadArgumentsNameTheProblemAndWriteNothing) {
  const fs::path out = TempDir("bad.yaml");
  const std::string report = (Calibrated() / "report.json").string();
  Result r = RunSimucal("export --calibration " + report + " --run run01 --format ros --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("--format must be kalibr, matrix or thermal_table"));
  r = RunSimucal("export --calibration " + report + " --format kalibr --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("holds 2 runs (run01, run02): choose one with --run"));
  // The message lists the runs there are, for export and apply alike.
  r = RunSimucal("export --calibration " + report + " --run run09 --format kalibr --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("has no run 'run09' (its runs: run01, run02)"));
  r = RunSimucal("apply --calibration " + report + " --run run09 --in " +
                 (Calibrated() / "run01" / "imu.csv").string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("has no run 'run09' (its runs: run01, run02)"));
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace simucal
