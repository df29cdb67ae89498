cmake_minimum_required(VERSION 3.16)
project(simucal CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# No -march=native: Debian's prebuilt Ceres and Eigen must agree on alignment
# (ceres-solver#552).
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

option(SIMUCAL_BUILD_TESTS "Build the tests" ON)
option(SIMUCAL_BUILD_BENCH "Build the benchmarks (bench/, Google Benchmark)" ON)
option(SIMUCAL_BUILD_PYTHON "Build the Python module (python/; Debian's pybind11-dev, python3-dev, python3-numpy)" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
# fast_float (libfast-float-dev, header-only): the number parser of imu.csv.
find_path(FAST_FLOAT_INCLUDE_DIR fast_float/fast_float.h)
if(NOT FAST_FLOAT_INCLUDE_DIR)
  message(FATAL_ERROR "fast_float/fast_float.h not found: install libfast-float-dev (scripts/setup installs it)")
endif()
find_package(SQLite3)  # ROS 2 bags (below)
# SIMUCAL_DEP_<dependency>: how the libraries below name Ceres, glog,
# gflags, yaml-cpp, zlib and sqlite3, so that the command line alone links
# their static archives.
include(cmake/static_deps.cmake)

# src/: the library, one folder a layer (docs/design.md "Layers"): base,
# model, plan, data (with io/), noise, sim, methods, report. No Ceres problems here.
add_library(simucal_core STATIC
  src/base/huge_page_allocator.cc
  src/base/statistics.cc
  src/model/params.cc
  src/model/extended_params.cc
  src/model/frames.cc
  src/model/earth.cc
  src/model/gauss_markov.cc
  src/model/thermal.cc
  src/plan/plan.cc
  src/plan/plan_make.cc
  src/data/campaign.cc
  src/data/grade.cc
  src/data/log_temperature.cc
  src/data/measurements.cc
  src/data/segmentation.cc
  src/data/sensor_units.cc
  src/data/unit_spec.cc
  src/data/io/campaign_dir.cc
  src/data/io/campaign_folder.cc
  src/data/io/campaign_yaml.cc
  src/data/io/file_util.cc
  src/data/io/imu_cache.cc
  src/data/io/imu_csv.cc
  src/data/io/imutk_import.cc
  src/data/io/segments_csv.cc
  src/data/io/truth_json.cc
  src/data/io/unit_yaml.cc
  src/data/io/yaml_reader.cc
  src/noise/allan.cc
  src/noise/noise_model.cc
  src/noise/static_check.cc
  src/noise/noise_analysis.cc
  src/noise/noise_json.cc
  src/sim/simulator.cc
  src/sim/static_log.cc
  src/methods/closed_form.cc
  src/methods/handheld_start.cc
  src/methods/analytic_errors.cc
  src/methods/study.cc
  src/methods/diagnosis.cc
  src/report/report.cc
  src/report/apply.cc
  src/report/report_summary.cc
  src/report/export.cc
  src/report/run_stats.cc
  src/report/verdict.cc
)
target_include_directories(simucal_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(simucal_core SYSTEM PRIVATE ${FAST_FLOAT_INCLUDE_DIR})
target_link_libraries(simucal_core PUBLIC Eigen3::Eigen ${SIMUCAL_DEP_glog__glog} Threads::Threads
  PRIVATE ${SIMUCAL_DEP_yaml_cpp} nlohmann_json::nlohmann_json ${SIMUCAL_DEP_ZLIB__ZLIB})

# ROS bags (docs/formats.md "ROS bags"), a library of its own so that only
# the command line and its tests link ROS. ROS 1: Debian's rosbag_storage
# (librosbag-storage-dev) and sensor_msgs (libsensor-msgs-dev). Their CMake
# configs are catkin's and pull pluginlib's ament packaging (and a Python
# with ament_package) into our configure, so the headers and libraries are
# found directly. rosbag/bag.h includes pluginlib, class_loader, rcpputils,
# rcutils and ament_index_cpp, installed by Debian under include/<name>/.
# ROS 2: sqlite3 (libsqlite3-dev); CDR is decoded here. Required:
# scripts/setup installs them.
set(_simucal_ros_hint "ROS bag support needs librosbag-storage-dev, libsensor-msgs-dev and libsqlite3-dev (scripts/setup installs them)")
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h)
find_path(SENSOR_MSGS_INCLUDE_DIR sensor_msgs/Imu.h)
set(_simucal_ros_include_vars ROSBAG_INCLUDE_DIR SENSOR_MSGS_INCLUDE_DIR)
foreach(_pkg_header pluginlib:pluginlib/class_loader.hpp class_loader:class_loader/class_loader.hpp
        rcpputils:rcpputils/shared_library.hpp rcutils:rcutils/types.h
        ament_index_cpp:ament_index_cpp/get_package_prefix.hpp)
  string(REPLACE ":" ";" _pair ${_pkg_header})
  list(GET _pair 0 _pkg)
  list(GET _pair 1 _header)
  string(TOUPPER ${_pkg} _var)
  find_path(${_var}_INCLUDE_DIR ${_header} PATH_SUFFIXES ${_pkg})
  list(APPEND _simucal_ros_include_vars ${_var}_INCLUDE_DIR)
endforeach()
set(_simucal_ros_library_vars)
foreach(_lib rosbag_storage roscpp_serialization rostime cpp_common)
  string(TOUPPER ${_lib} _var)
  find_library(${_var}_LIBRARY ${_lib})
  list(APPEND _simucal_ros_library_vars ${_var}_LIBRARY)
endforeach()
foreach(_var ${_simucal_ros_include_vars} ${_simucal_ros_library_vars})
  if(NOT ${_var})
    message(FATAL_ERROR "${_simucal_ros_hint}: ${_var} not found")
  endif()
endforeach()
if(NOT SQLite3_FOUND)
  message(FATAL_ERROR "${_simucal_ros_hint}: sqlite3 not found")
endif()

set(_simucal_ros_includes)
foreach(_var ${_simucal_ros_include_vars})
  list(APPEND _simucal_ros_includes ${${_var}})
endforeach()
list(REMOVE_DUPLICATES _simucal_ros_includes)
set(_simucal_ros_libraries)
foreach(_var ${_simucal_ros_library_vars})
  list(APPEND _simucal_ros_libraries ${${_var}})
endforeach()

add_library(simucal_bags STATIC
  src/data/io/imu_bag.cc
  src/data/io/bag_topics.cc
  src/data/io/cdr_imu.cc
  src/data/io/ros1_bag_loader.cc
  src/data/io/ros2_bag.cc
  src/data/io/bag_campaign.cc
)
target_link_libraries(simucal_bags PUBLIC simucal_core PRIVATE ${SIMUCAL_DEP_yaml_cpp} ${SIMUCAL_DEP_SQLite__SQLite3}
  ${CMAKE_DL_LIBS})
target_compile_definitions(simucal_bags PRIVATE SIMUCAL_MODULE_DIR="${CMAKE_CURRENT_BINARY_DIR}")
# The ROS 1 reader is a module of its own, loaded by simucal only for a ROS 1
# bag (src/data/io/ros1_bag_loader.cc): linked into simucal, the ROS
# libraries (and roslib, rospack, boost, Python behind them) cost every
# command 15 ms of start-up.
add_library(simucal_ros1 MODULE
  src/data/io/ros1_bag.cc
  src/data/io/ros1_bag_module.cc
  src/data/io/bag_topics.cc
)
target_include_directories(simucal_ros1 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# ROS headers are not ours: system includes, so their warnings stay theirs.
target_include_directories(simucal_ros1 SYSTEM PRIVATE ${_simucal_ros_includes})
target_include_directories(simucal_ros1 SYSTEM PRIVATE $<TARGET_PROPERTY:glog::glog,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(simucal_ros1 PRIVATE $<TARGET_PROPERTY:glog::glog,INTERFACE_COMPILE_DEFINITIONS>)
target_link_libraries(simucal_ros1 PRIVATE ${SIMUCAL_GLOG_SHARED} ${SIMUCAL_GFLAGS_SHARED} ${_simucal_ros_libraries})
set_target_properties(simucal_ros1 PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# cost_functions/: one autodiff functor per measurement type (headers) and
# the preintegration of a turn they consume.
add_library(simucal_cost_functions STATIC
  cost_functions/turn_preintegration.cc
  cost_functions/motion_preintegration.cc
  cost_functions/motion_link_cost.cc
)
target_link_libraries(simucal_cost_functions PUBLIC simucal_core ${SIMUCAL_DEP_Ceres__ceres})

# problems/: the Ceres problems built from a campaign, and their covariance.
# One translation unit per heavy autodiff instantiation keeps builds parallel.
add_library(simucal_problems STATIC
  problems/jacobian_covariance.cc
  problems/joint_problem.cc
  problems/joint_calibration.cc
  problems/model_selection.cc
  problems/model_study.cc
  problems/campaign_calibration.cc
  problems/joint_study.cc
  problems/joint_study_summary.cc
  problems/plan_evaluate.cc
  problems/plan_require.cc
  problems/plan_thermal.cc
  problems/thermal_calibration.cc
  problems/thermal_joint.cc
)
target_link_libraries(simucal_problems PUBLIC simucal_cost_functions simucal_core ${SIMUCAL_DEP_Ceres__ceres}
  Threads::Threads)
# The Python module (a shared object) links these static libraries, so
# they are position independent, with or without the module, so that the
# command line runs the same code either way.
set_target_properties(simucal_core simucal_cost_functions simucal_problems PROPERTIES POSITION_INDEPENDENT_CODE ON)

# tools/: the command line; the only place that reads flags.
add_executable(simucal
  tools/simucal_main.cc
  tools/simulate_cmd.cc
  tools/calibrate_cmd.cc
  tools/segment_cmd.cc
  tools/import_cmd.cc
  tools/import_bag_cmd.cc
  tools/apply_cmd.cc
  tools/summarize_cmd.cc
  tools/report_cmd.cc
  tools/export_cmd.cc
  tools/consistency_cmd.cc
  tools/model_study_cmd.cc
  tools/study_cmd.cc
  tools/flags_help.cc
  tools/common_flags.cc
  tools/plan_cmd.cc
  tools/noise_cmd.cc
  tools/simulate_static_cmd.cc
)
target_link_libraries(simucal PRIVATE simucal_problems simucal_bags simucal_core ${SIMUCAL_DEP_gflags}
  ${SIMUCAL_DEP_glog__glog})
# The command line alone takes the static archives (cmake/static_deps.cmake).
set_target_properties(simucal PROPERTIES SIMUCAL_STATIC_LINK ON)
# Position-dependent: the loader has none of the executable's 5,800
# relative relocations to apply at every start (0.7 ms of `simucal xx`).
# The libraries it loads keep their random addresses.
if(SIMUCAL_STATIC_DEPS)
  target_link_options(simucal PRIVATE -no-pie)
endif()
add_dependencies(simucal simucal_ros1)  # import-bag loads it for ROS 1 bags
# simucal report runs this script (matplotlib) on the folder it writes.
target_compile_definitions(simucal PRIVATE
  SIMUCAL_REPORT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/tools/report/simucal_report.py"
  SIMUCAL_NOISE_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/tools/report/simucal_noise_plot.py")

# python/: the Python module, `import simucal` with build/python on
# PYTHONPATH (README "Python"). A front end beside tools/: simucal/__init__.py
# (the documented functions) over simucal._core (pybind11), which calls the
# library as the command line does. Built for Debian's /usr/bin/python3 (a
# pyenv python3 first on PATH has neither Debian's numpy nor its ABI);
# -DPython_EXECUTABLE=... chooses another.
if(SIMUCAL_BUILD_PYTHON)
  set(_simucal_python_hint "the Python module needs pybind11-dev, python3-dev and python3-numpy (scripts/setup installs them); -DSIMUCAL_BUILD_PYTHON=OFF builds without it")
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for and tested with")
  endif()
  find_package(Python 3 COMPONENTS Interpreter Development.Module)
  if(NOT Python_Interpreter_FOUND OR NOT Python_Development.Module_FOUND)
    message(FATAL_ERROR "${_simucal_python_hint}: Python headers not found for ${Python_EXECUTABLE}")
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "${_simucal_python_hint}: pybind11 not found")
  endif()
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy" RESULT_VARIABLE _simucal_numpy_rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(NOT _simucal_numpy_rc EQUAL 0)
    message(FATAL_ERROR "${_simucal_python_hint}: ${Python_EXECUTABLE} cannot import numpy")
  endif()
  # NO_EXTRAS: no link-time optimisation of the module (a minute of link
  # time for the binding layer only).
  pybind11_add_module(simucal_python MODULE NO_EXTRAS python/simucal_module.cc)
  target_link_libraries(simucal_python PRIVATE simucal_problems simucal_core)
  set_target_properties(simucal_python PROPERTIES OUTPUT_NAME _core
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/simucal)
  configure_file(python/simucal/__init__.py ${CMAKE_BINARY_DIR}/python/simucal/__init__.py COPYONLY)
  message(STATUS "Python module: ${CMAKE_BINARY_DIR}/python/simucal (for ${Python_EXECUTABLE})")
endif()

if(SIMUCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # The shared real logs (the Xsens log of tests/problems); tests that need
  # one skip when it is absent.
  set(SIMUCAL_DATASETS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/datasets" CACHE PATH
    "folder of the shared real datasets (xsens-imutk)")
  # Every test binary built is registered: one helper for all of them. Each
  # may run the simucal binary (SIMUCAL_BINARY), so each is built after it.
  function(simucal_test name)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE simucal_problems simucal_core GTest::gtest GTest::gmock GTest::gtest_main
      Ceres::ceres nlohmann_json::nlohmann_json)
    target_compile_definitions(${name} PRIVATE
      SIMUCAL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
      SIMUCAL_DATASETS_DIR="${SIMUCAL_DATASETS_DIR}"
      SIMUCAL_BINARY="$<TARGET_FILE:simucal>")
    add_dependencies(${name} simucal)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endfunction()

  simucal_test(model_test tests/model/model_test.cc)
  simucal_test(extended_model_test tests/model/extended_model_test.cc)
  simucal_test(motion_link_test tests/cost_functions/motion_link_test.cc)
  simucal_test(plan_test tests/plan/plan_test.cc)
  simucal_test(simulator_test tests/sim/simulator_test.cc)
  simucal_test(io_test tests/data/io_test.cc)
  simucal_test(imu_csv_parallel_test tests/data/imu_csv_parallel_test.cc)
  simucal_test(thermal_data_test tests/data/thermal_data_test.cc)
  simucal_test(closed_form_test tests/methods/closed_form_test.cc)
  simucal_test(exact_shortcuts_test tests/methods/exact_shortcuts_test.cc)
  simucal_test(segmentation_test tests/data/segmentation_test.cc)
  simucal_test(analytic_errors_test tests/methods/analytic_errors_test.cc)
  simucal_test(study_test tests/methods/study_test.cc)
  simucal_test(joint_test tests/problems/joint_test.cc)
  simucal_test(extended_joint_test tests/problems/extended_joint_test.cc)
  simucal_test(thermal_test tests/problems/thermal_test.cc)
  simucal_test(thermal_joint_test tests/problems/thermal_joint_test.cc)
  simucal_test(trust_test tests/problems/trust_test.cc)
  simucal_test(dataset_test tests/tools/dataset_test.cc)
  simucal_test(units_test tests/data/units_test.cc)
  simucal_test(extended_apply_test tests/data/extended_apply_test.cc)
  simucal_test(strict_config_test tests/data/strict_config_test.cc)
  simucal_test(imperfect_log_test tests/data/imperfect_log_test.cc)
  simucal_test(stream_measurements_test tests/data/stream_measurements_test.cc)
  simucal_test(thermal_stream_test tests/problems/thermal_stream_test.cc)
  simucal_test(grade_test tests/data/grade_test.cc)
  simucal_test(handheld_test tests/problems/handheld_test.cc)
  simucal_test(cli_test tests/tools/cli_test.cc)
  simucal_test(report_test tests/tools/report_test.cc)
  simucal_test(export_test tests/tools/export_test.cc)
  simucal_test(counts_test tests/tools/counts_test.cc)
  target_link_libraries(export_test PRIVATE yaml-cpp)
  simucal_test(plan_design_test tests/problems/plan_design_test.cc)
  simucal_test(plan_thermal_test tests/problems/plan_thermal_test.cc)
  simucal_test(diagnosis_test tests/methods/diagnosis_test.cc)
  simucal_test(verdict_test tests/report/verdict_test.cc)
  simucal_test(verdict_cases_test tests/tools/verdict_cases_test.cc)
  simucal_test(bag_test tests/data/bag_test.cc)
  target_link_libraries(bag_test PRIVATE simucal_bags)
  simucal_test(import_bag_test tests/tools/import_bag_test.cc)
  simucal_test(allan_test tests/noise/allan_test.cc)
  simucal_test(noise_cli_test tests/tools/noise_cli_test.cc)

  # The fuzz targets without libFuzzer (fuzz/replay_main.cc), linked against
  # the reader sources alone, each replaying its seeds: a reader dependency
  # missing from fuzz/readers_sources.cmake fails this build's link, and a
  # seed that breaks a target's checks fails ctest, on every build.
  include(fuzz/readers_sources.cmake)
  add_library(simucal_readers_only STATIC ${SIMUCAL_READER_SOURCES})
  target_include_directories(simucal_readers_only PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(simucal_readers_only SYSTEM PRIVATE ${FAST_FLOAT_INCLUDE_DIR})
  target_link_libraries(simucal_readers_only PUBLIC Eigen3::Eigen glog::glog Threads::Threads
    PRIVATE yaml-cpp nlohmann_json::nlohmann_json ZLIB::ZLIB)
  foreach(name IN LISTS SIMUCAL_FUZZ_TARGETS)
    add_executable(${name}_replay fuzz/${name}_fuzz.cc fuzz/replay_main.cc)
    target_link_libraries(${name}_replay PRIVATE simucal_readers_only)
    file(GLOB seeds CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${name}/*)
    add_test(NAME fuzz_seeds_${name} COMMAND ${name}_replay ${seeds})
  endforeach()

  # The Python module against the command line (unittest, Debian's python3).
  if(SIMUCAL_BUILD_PYTHON)
    add_test(NAME python_module_test
             COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/python/simucal_test.py -v)
    set_tests_properties(python_module_test PROPERTIES
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SIMUCAL_BINARY=$<TARGET_FILE:simucal>;SIMUCAL_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}"
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
endif()

if(SIMUCAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(simucal_bench bench/joint_bench.cc bench/noise_bench.cc bench/plan_bench.cc bench/fast_bench.cc)
  target_link_libraries(simucal_bench PRIVATE simucal_problems simucal_core benchmark::benchmark)
  target_compile_definitions(simucal_bench PRIVATE SIMUCAL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                                   SIMUCAL_BINARY="$<TARGET_FILE:simucal>")
  add_dependencies(simucal_bench simucal)
endif()
