// simucal import-bag as a user runs it, on bags written by other programs:
// ROS 1 bags by Debian's rosbag (python3-rosbag, python3-sensor-msgs), ROS 2
// bags by Python's sqlite3 with CDR bytes packed by struct
// (tests/tools/write_bag.py), from the samples of a small simulated campaign.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "src/data/io/campaign_io.h"
#include "tests/cli_helpers.h"

namespace simucal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing_cli::Result;
using testing_cli::RunShell;
using testing_cli::RunSimucal;

fs::path TempPath(const std::string& name) { return testing_cli::TempPath("simucal_import_bag_test", name); }

// An empty folder of that name.
fs::path TempDir(const std::string& name) {
  const fs::path p = TempPath(name);
  fs::create_directories(p);
  return p;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Debian's interpreter: its rosbag is not in a pyenv or venv python3.
Result WriteBag(const std::string& args) {
  return RunShell("/usr/bin/python3 " SIMUCAL_SOURCE_DIR "/tests/tools/write_bag.py " + args);
}

// A short simulated campaign (rate output, 10 Hz, about 1600 samples), and
// the first 100 samples of its log for the bags of the error cases.
class ImportBagTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim_ = new fs::path(TempPath("sim"));
    const Result r = RunSimucal("simulate --out " + sim_->string() +
                                " --output rate --rate_hz 10 --static_s 4 --turn_s 4 --move_s 2 --seed 15");
    ASSERT_EQ(r.code, 0) << r.out;
    small_csv_ = new fs::path(TempPath("small.csv"));
    std::ifstream in(*sim_ / "run01" / "imu.csv");
    std::ofstream out(*small_csv_);
    std::string line;
    for (int i = 0; i < 101 && std::getline(in, line); ++i) out << line << "\n";
  }
  static void TearDownTestSuite() {
    delete sim_;
    delete small_csv_;
  }
  static std::string Sim(const std::string& name) { return (*sim_ / name).string(); }
  static std::string SmallCsv() { return small_csv_->string(); }
  // A bag of format ros1 or ros2 from SmallCsv(), write_bag.py's options
  // (the error to put in) before it.
  static Result WriteSmallBag(const std::string& format, const std::string& options, const std::string& out) {
    return WriteBag("--format " + format + " " + options + " --csv " + SmallCsv() + " --out " + out);
  }

  // Imports expecting failure: exit 2, the message, and nothing written.
  static std::string ImportFails(const std::string& args, const fs::path& out) {
    const Result r = RunSimucal("import-bag " + args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_FALSE(fs::exists(out)) << out;
    for (const auto& entry : fs::directory_iterator(out.parent_path())) {
      EXPECT_THAT(entry.path().filename().string(), ::testing::Not(HasSubstr(".partial"))) << entry.path();
    }
    return r.out;
  }

  static fs::path* sim_;
  static fs::path* small_csv_;
};

fs::path* ImportBagTest::sim_ = nullptr;
fs::path* ImportBagTest::small_csv_ = nullptr;

// REPORT.json without the campaign's folder name.
nlohmann::json Report(const fs::path& campaign) {
  const fs::path out = campaign.string() + ".json";
  const Result r = RunSimucal("calibrate --campaign " + campaign.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 0) << r.out;
  nlohmann::json j = nlohmann::json::parse(Slurp(out));
  j.erase("campaign");
  return j;
}

TEST_F(ImportBagTest, Ros1AndRos2BagsCalibrateExactlyAsTheirCsv) {
  const fs::path dir = TempDir("same");
  const std::string csv = Sim("run01/imu.csv");
  // Stamps 1.7e9 s on: t must keep every digit of the CSV's.
  // The ROS 1 bag's chunks lz4-compressed (the error cases' are plain).
  ASSERT_EQ(WriteBag("--format ros1 --compression lz4 --csv " + csv + " --out " + (dir / "r1.bag").string()).code, 0);
  ASSERT_EQ(WriteBag("--format ros2 --metadata --csv " + csv + " --out " + (dir / "r2").string()).code, 0);
  ASSERT_EQ(WriteBag("--format ros2 --cdr be --csv " + csv + " --out " + (dir / "be.db3").string()).code, 0);
  ASSERT_EQ(WriteBag("--format ros2 --cdr xcdr2 --csv " + csv + " --out " + (dir / "x2.db3").string()).code, 0);
  const std::string site = " --plan " + Sim("plan.yaml") + " --latitude_deg 56.84 --height_m 270";
  for (const char* bag : {"r1.bag", "r2", "be.db3", "x2.db3"}) {
    const Result r = RunSimucal("import-bag --bag " + (dir / bag).string() + " --topic /imu --out " +
                                (dir / (std::string("c_") + bag)).string() + site);
    ASSERT_EQ(r.code, 0) << bag << ": " << r.out;
    EXPECT_THAT(r.out, HasSubstr("topic /imu")) << bag;
    EXPECT_THAT(r.out, HasSubstr("frame_id 'imu_0'")) << bag;
    EXPECT_THAT(r.out, HasSubstr("(10 Hz), 0 gap(s)")) << bag;
    // write_bag.py: received 2 ms after the stamp plus up to 0.12 ms.
    EXPECT_THAT(r.out, HasSubstr("0.002 .. 0.00212 s")) << bag;
    EXPECT_THAT(r.out, HasSubstr("t = header stamp - 1700000000 s")) << bag;
  }
  // Both byte orders and both CDR versions decode to the same samples.
  const std::string ros1 = Slurp(dir / "c_r1.bag" / "run01" / "imu.csv");
  for (const char* c : {"c_r2", "c_be.db3", "c_x2.db3"}) EXPECT_EQ(Slurp(dir / c / "run01" / "imu.csv"), ros1) << c;
  EXPECT_EQ(Slurp(dir / "c_r1.bag" / "plan.yaml"), Slurp(Sim("plan.yaml")));
  const Campaign imported = LoadCampaign((dir / "c_r1.bag").string());
  EXPECT_EQ(imported.config.output, OutputKind::kRate);
  EXPECT_EQ(imported.config.simulation.at("time_origin_s"), "1700000000");
  EXPECT_FALSE(imported.runs[0].segments.has_value());

  // The same samples from the simulator's CSV, in the imported campaign's
  // configuration: the reports are identical to the last bit.
  const fs::path ref = dir / "csv";
  fs::create_directories(ref / "run01");
  fs::copy_file(dir / "c_r1.bag" / "campaign.yaml", ref / "campaign.yaml");
  fs::copy_file(Sim("plan.yaml"), ref / "plan.yaml");
  fs::copy_file(csv, ref / "run01" / "imu.csv");
  const nlohmann::json expected = Report(ref);
  ASSERT_TRUE(expected["runs"][0]["parameters"].contains("gyro_scale_x")) << expected.dump();
  EXPECT_EQ(Report(dir / "c_r1.bag"), expected);
  EXPECT_EQ(Report(dir / "c_r2"), expected);
}

TEST_F(ImportBagTest, AHandheldSessionNeedsGravityOrLatitude) {
  const fs::path dir = TempDir("handheld");
  const std::string bag = (dir / "h.db3").string();
  ASSERT_EQ(WriteBag("--format ros2 --csv " + SmallCsv() + " --out " + bag).code, 0);
  EXPECT_THAT(ImportFails("--bag " + bag + " --topic /imu", dir / "none"), HasSubstr("give the site: --gravity_mps2"));
  // A site flag that is no site, refused before the bag is read (not
  // dropped, as nan was, nor left to calibrate to find).
  EXPECT_THAT(ImportFails("--bag " + bag + " --topic /imu --gravity_mps2 nan", dir / "none"),
              HasSubstr("--gravity_mps2 must be a positive number of m/s^2 (or 0: not given), not nan"));
  EXPECT_THAT(ImportFails("--bag " + bag + " --topic /imu --gravity_mps2 9.7", dir / "none"),
              HasSubstr("--gravity_mps2 9.7 m/s^2 is a g no site on the Earth's surface has"));
  EXPECT_THAT(ImportFails("--bag " + bag + " --topic /imu --latitude_deg nan", dir / "none"),
              HasSubstr("--latitude_deg nan is not a latitude (-90 .. 90)"));
  EXPECT_THAT(ImportFails("--bag " + bag + " --topic /imu --plan " + Sim("plan.yaml") + " --gravity_mps2 9.81",
                          dir / "none"),
              HasSubstr("--plan (a turntable campaign) needs the site's --latitude_deg"));
  const Result r = RunSimucal("import-bag --bag " + bag + " --topic /imu --gravity_mps2 9.8155 --out " +
                              (dir / "c").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("a handheld session (no plan.yaml)"));
  const Campaign c = LoadCampaign((dir / "c").string());
  EXPECT_FALSE(c.plan.has_value());
  EXPECT_EQ(c.config.gravity_mps2, 9.8155);
  EXPECT_FALSE(c.config.latitude_deg.has_value());
  EXPECT_EQ(c.runs[0].log.size(), 100u);
  // A second import into the same folder leaves the first alone.
  const Result again = RunSimucal("import-bag --bag " + bag + " --topic /imu --gravity_mps2 9.8 --out " +
                                  (dir / "c").string());
  EXPECT_EQ(again.code, 2);
  EXPECT_THAT(again.out, HasSubstr("already holds a campaign"));
  EXPECT_EQ(LoadCampaign((dir / "c").string()).config.gravity_mps2, 9.8155);
  // A folder without a campaign gets the files, unless one is there already.
  fs::create_directories(dir / "d" / "run01");
  const Result clash = RunSimucal("import-bag --bag " + bag + " --topic /imu --gravity_mps2 9.8 --out " +
                                  (dir / "d").string());
  EXPECT_EQ(clash.code, 2);
  EXPECT_THAT(clash.out, HasSubstr("already holds run01; choose another --out"));
  EXPECT_FALSE(fs::exists(dir / "d" / "campaign.yaml"));
  EXPECT_TRUE(fs::is_empty(dir / "d" / "run01"));
}

TEST_F(ImportBagTest, AMissingTopicOrAnotherTypeListsTheTopicsThereAre) {
  const fs::path dir = TempDir("topics");
  const std::string ros1 = (dir / "t.bag").string(), ros2 = (dir / "t.db3").string();
  ASSERT_EQ(WriteSmallBag("ros1", "--topic /imu/data", ros1).code, 0);
  ASSERT_EQ(WriteSmallBag("ros2", "--topic /imu/data", ros2).code, 0);
  const std::string site = " --gravity_mps2 9.81";
  EXPECT_THAT(ImportFails("--bag " + ros1 + " --topic /imu" + site, dir / "c"),
              HasSubstr(ros1 + ": no topic '/imu'; topics in the bag: /imu/data (sensor_msgs/Imu, 100 messages), "
                               "/status (std_msgs/String, 1 messages)"));
  EXPECT_THAT(ImportFails("--bag " + ros1 + " --topic /status" + site, dir / "c"),
              HasSubstr("topic '/status' holds std_msgs/String, not sensor_msgs/Imu; topics in the bag:"));
  EXPECT_THAT(ImportFails("--bag " + ros2 + " --topic /imu" + site, dir / "c"),
              HasSubstr(ros2 + ": no topic '/imu'; topics in the bag: /imu/data (sensor_msgs/msg/Imu, 100 "
                               "messages), /status (std_msgs/msg/String, 1 messages)"));
  EXPECT_THAT(ImportFails("--bag " + ros2 + " --topic /status" + site, dir / "c"),
              HasSubstr("topic '/status' holds std_msgs/msg/String, not sensor_msgs/msg/Imu; topics in the bag:"));
}

TEST_F(ImportBagTest, ReorderedOrDuplicateStampsNameTheMessage) {
  const fs::path dir = TempDir("stamps");
  const std::string ros1 = (dir / "r.bag").string(), ros2 = (dir / "d.db3").string();
  // Messages 40 and 41 swap stamps; message 61 repeats message 60's.
  ASSERT_EQ(WriteSmallBag("ros1", "--reorder 40", ros1).code, 0);
  ASSERT_EQ(WriteSmallBag("ros2", "--duplicate 60", ros2).code, 0);
  const std::string site = " --topic /imu --gravity_mps2 9.81";
  const std::string reordered = ImportFails("--bag " + ros1 + site, dir / "c");
  EXPECT_THAT(reordered, HasSubstr(ros1 + ": topic '/imu': message 41 of 100 (header stamp 1700000003.900000000 s"));
  EXPECT_THAT(reordered, HasSubstr("is stamped before message 40 (1700000004.000000000 s"));
  EXPECT_THAT(reordered, HasSubstr("reordered"));
  EXPECT_THAT(ImportFails("--bag " + ros2 + site, dir / "c"),
              HasSubstr("message 61 of 100 (header stamp 1700000005.900000000 s, received 1700000006.0"));
  EXPECT_THAT(ImportFails("--bag " + ros2 + site, dir / "c"),
              HasSubstr("has the same header stamp as message 60: a duplicate"));
}

// Two IMUs on one topic (every second message from frame imu_1): one
// calibration of their interleaved samples would be neither's, with a
// verdict ok (a break-it probe: 192 sigma off both units). Refused at the
// first message of the other frame.
TEST_F(ImportBagTest, TwoFramesOnOneTopicAreTwoSensors) {
  const fs::path dir = TempDir("frames");
  const std::string ros1 = (dir / "f.bag").string(), ros2 = (dir / "f.db3").string();
  ASSERT_EQ(WriteSmallBag("ros1", "--other_frame 2", ros1).code, 0);
  ASSERT_EQ(WriteSmallBag("ros2", "--other_frame 2", ros2).code, 0);
  const std::string site = " --topic /imu --gravity_mps2 9.81";
  for (const std::string& bag : {ros1, ros2}) {
    const std::string error = ImportFails("--bag " + bag + site, dir / "c");
    EXPECT_THAT(error, HasSubstr(bag + ": topic '/imu', message 2: header.frame_id 'imu_1' where the messages before "
                                       "it have 'imu_0': two sensors publish on this topic"));
    EXPECT_FALSE(fs::exists(dir / "c"));
  }
}

TEST_F(ImportBagTest, McapAndOtherFilesAreRefusedClearly) {
  const fs::path dir = TempDir("mcap");
  std::ofstream(dir / "x.mcap", std::ios::binary) << "\x89MCAP0\r\n" << std::string(64, '\0');
  const std::string site = " --topic /imu --gravity_mps2 9.81";
  EXPECT_THAT(ImportFails("--bag " + (dir / "x.mcap").string() + site, dir / "c"),
              HasSubstr("an MCAP bag: not read, since Debian 12 packages no MCAP reader"));
  // A ROS 2 bag folder whose metadata says mcap.
  fs::create_directories(dir / "bag");
  std::ofstream(dir / "bag" / "metadata.yaml")
      << "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths: [bag_0.mcap]\n";
  EXPECT_THAT(ImportFails("--bag " + (dir / "bag").string() + site, dir / "c"),
              HasSubstr("metadata.yaml: an MCAP bag: not read"));
  // Compressed ROS 2 bags: by their metadata, or by zstd's magic.
  fs::create_directories(dir / "zbag");
  std::ofstream(dir / "zbag" / "metadata.yaml")
      << "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths: [bag_0.db3.zstd]\n"
         "  compression_format: zstd\n  compression_mode: FILE\n";
  EXPECT_THAT(ImportFails("--bag " + (dir / "zbag").string() + site, dir / "c"),
              HasSubstr("a compressed ROS 2 bag (zstd, mode FILE): not read"));
  std::ofstream(dir / "zbag" / "bag_0.db3.zstd", std::ios::binary) << "\x28\xb5\x2f\xfd" << std::string(16, '\0');
  EXPECT_THAT(ImportFails("--bag " + (dir / "zbag" / "bag_0.db3.zstd").string() + site, dir / "c"),
              HasSubstr("zstd-compressed"));
  std::ofstream(dir / "x.csv") << "t,gx,gy,gz,ax,ay,az\n";
  EXPECT_THAT(ImportFails("--bag " + (dir / "x.csv").string() + site, dir / "c"),
              HasSubstr("not a ROS bag: a ROS 1 bag starts with '#ROSBAG V2.0'"));
  EXPECT_THAT(ImportFails("--bag " + (dir / "none.bag").string() + site, dir / "c"), HasSubstr("no such bag"));
}

}  // namespace
}  // namespace simucal
