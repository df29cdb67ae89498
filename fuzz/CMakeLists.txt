# libFuzzer targets for the campaign file readers, a project of its own:
#   cmake -S fuzz -B build-fuzz -G Ninja && cmake --build build-fuzz
#   ctest --test-dir build-fuzz       # each target, bounded, on its seeds
#   fuzz/run_long.sh TARGET SECONDS   # a longer run on demand
# Only the reader sources are compiled (no Ceres), with clang's libFuzzer,
# AddressSanitizer and UndefinedBehaviorSanitizer; yaml-cpp, zlib and glog
# are Debian's, not instrumented.
cmake_minimum_required(VERSION 3.16)
if(NOT DEFINED CMAKE_CXX_COMPILER)
  set(CMAKE_CXX_COMPILER clang++)
endif()
project(simucal_fuzz CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang++ (found ${CMAKE_CXX_COMPILER_ID}); "
                      "configure a fresh build folder with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

# Length of each ctest run: it stops at whichever bound comes first. With
# -seed=1 and address randomisation off (libFuzzer keys its tables of
# recent compares by address), a run that ends by its count is the same
# run every time.
set(SIMUCAL_FUZZ_SECONDS 20 CACHE STRING "ctest: seconds each target fuzzes at most")
set(SIMUCAL_FUZZ_RUNS 10000 CACHE STRING "ctest: inputs each target tries at most")
find_program(SETARCH setarch)
set(no_aslr)
if(SETARCH)
  set(no_aslr ${SETARCH} -R)
endif()

get_filename_component(SIMUCAL_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(glog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
# fast_float (libfast-float-dev, header-only): imu_csv.cc's number parser.
find_path(FAST_FLOAT_INCLUDE_DIR fast_float/fast_float.h)
if(NOT FAST_FLOAT_INCLUDE_DIR)
  message(FATAL_ERROR "fast_float/fast_float.h not found: install libfast-float-dev (scripts/fuzz installs it)")
endif()

set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined)
add_compile_options(-O1 -g -fno-omit-frame-pointer ${sanitize} -Wall -Wextra -Wno-unused-parameter)
add_link_options(${sanitize})

# The readers and what they link against (fuzz/readers_sources.cmake, the
# list the main build's seed replays link too), with coverage for the fuzzer.
include(${CMAKE_CURRENT_SOURCE_DIR}/readers_sources.cmake)
list(TRANSFORM SIMUCAL_READER_SOURCES PREPEND ${SIMUCAL_ROOT}/)
add_library(simucal_readers STATIC ${SIMUCAL_READER_SOURCES})
target_compile_options(simucal_readers PRIVATE -fsanitize=fuzzer-no-link)
target_include_directories(simucal_readers PUBLIC ${SIMUCAL_ROOT})
target_include_directories(simucal_readers SYSTEM PRIVATE ${FAST_FLOAT_INCLUDE_DIR})
target_link_libraries(simucal_readers PUBLIC Eigen3::Eigen glog::glog Threads::Threads
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json ZLIB::ZLIB)

enable_testing()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
foreach(name IN LISTS SIMUCAL_FUZZ_TARGETS)
  set(target ${name}_fuzz)
  add_executable(${target} ${target}.cc)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${target} PRIVATE simucal_readers)
  # The seeds are passed as files, not as a corpus folder, so that the
  # run adds nothing to the source tree; findings go to artifacts/.
  file(GLOB seeds CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}/*)
  list(JOIN seeds "," seed_list)
  add_test(NAME ${target}
    COMMAND ${no_aslr} $<TARGET_FILE:${target}> -seed=1 -runs=${SIMUCAL_FUZZ_RUNS}
      -max_total_time=${SIMUCAL_FUZZ_SECONDS} -timeout=5 -rss_limit_mb=2048
      -print_final_stats=1 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/${target}-
      -seed_inputs=${seed_list})
  set_tests_properties(${target} PROPERTIES TIMEOUT 120)
endforeach()
