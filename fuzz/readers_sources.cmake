# The reader sources and everything they call, relative to the repository
# root: the fuzz project (fuzz/CMakeLists.txt) builds them instrumented, the
# main build builds them alone into simucal_readers_only for the seed
# replays (fuzz_seeds_* in ctest), so a reader that gains a dependency not
# listed here fails the main build's link at once, not only scripts/fuzz.
# Not campaign_dir.cc: LoadCampaign only combines these readers.
# extended_params.cc: truth.json names the extended terms, and apply's
# CorrectLog in sensor_units.cc inverts them.
set(SIMUCAL_READER_SOURCES
  src/base/huge_page_allocator.cc
  src/data/io/campaign_yaml.cc
  src/data/io/cdr_imu.cc
  src/data/io/file_util.cc
  src/data/io/imu_csv.cc
  src/data/io/segments_csv.cc
  src/data/io/truth_json.cc
  src/data/io/yaml_reader.cc
  src/data/sensor_units.cc
  src/base/statistics.cc
  src/data/campaign.cc
  src/data/grade.cc
  src/model/earth.cc
  src/model/frames.cc
  src/model/params.cc
  src/model/extended_params.cc
  src/model/thermal.cc
  src/plan/plan.cc
  src/plan/plan_make.cc
)
set(SIMUCAL_FUZZ_TARGETS imu_csv segments_csv campaign_yaml plan_yaml truth_json cdr_imu)
