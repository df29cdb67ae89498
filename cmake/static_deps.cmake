# Start-up (issue 18): before main, the dynamic loader maps and relocates
# every shared library a program needs. For simucal those were 28 (glog,
# gflags, yaml-cpp, zlib, sqlite3, and behind Ceres' static archive
# SuiteSparse, CXSparse, LAPACK, BLAS, ATLAS), 10-12 ms of CPU for every
# command on the development machine (`simucal xx`). Debian ships static
# archives beside most of them; linking those leaves libstdc++, libc, libm,
# libgfortran, libgomp, libmetis and libunwind: 6-7 ms. GCC's archives of
# its runtimes leave libstdc++, libc, libm, libgcc_s, libmetis and
# libunwind; linked position-dependent (-no-pie, CMakeLists.txt), the
# executable's own 5,800 relocations go too: 5 ms.
#
# Only the command line links them. Debian's archives are not
# position-independent, so the Python module (a shared object) cannot take
# them, and the tests and benchmarks have no start-up to save: those link
# the shared libraries as before. Each dependency is therefore named in
# target_link_libraries by a variable, SIMUCAL_DEP_<name>, that chooses per
# consuming target: the static clone made here (simucal_static_<name>) for a
# target whose property SIMUCAL_STATIC_LINK is ON, the imported target
# otherwise. The results are the same either way (the same code runs).
option(SIMUCAL_STATIC_DEPS "The simucal command line links the static archives Debian ships (faster start-up)" ON)

# The shared glog and gflags for the ROS 1 module, which must not take a
# static archive (built for executables) into a shared object.
get_target_property(SIMUCAL_GLOG_SHARED glog::glog IMPORTED_LOCATION_RELEASE)
get_target_property(SIMUCAL_GFLAGS_SHARED gflags IMPORTED_LOCATION_RELEASE)

# The imported targets that get a static clone, and the variable name each
# is linked by.
set(_simucal_static_targets gflags glog::glog yaml-cpp ZLIB::ZLIB SQLite::SQLite3 Ceres::ceres CXSparse::CXSparse
    SuiteSparse::AMD SuiteSparse::CAMD SuiteSparse::CCOLAMD SuiteSparse::CHOLMOD SuiteSparse::COLAMD
    SuiteSparse::SPQR SuiteSparse::Config BLAS::BLAS LAPACK::LAPACK)

function(_simucal_clone_name target out)
  string(MAKE_C_IDENTIFIER "simucal_static_${target}" name)
  set(${out} ${name} PARENT_SCOPE)
endfunction()

# SIMUCAL_DEP_<C identifier of the target>: what the CMakeLists link.
foreach(target gflags glog::glog yaml-cpp ZLIB::ZLIB SQLite::SQLite3 Ceres::ceres)
  string(MAKE_C_IDENTIFIER "${target}" var)
  _simucal_clone_name(${target} clone)
  if(SIMUCAL_STATIC_DEPS AND TARGET ${target})
    set(SIMUCAL_DEP_${var} "$<IF:$<BOOL:$<TARGET_PROPERTY:SIMUCAL_STATIC_LINK>>,${clone},${target}>")
  else()
    set(SIMUCAL_DEP_${var} ${target})
  endif()
endforeach()

if(SIMUCAL_STATIC_DEPS)
  # The archive beside a shared library file ("" when there is none).
  function(_simucal_archive_of file out)
    set(${out} "" PARENT_SCOPE)
    if(file MATCHES "\\.so(\\.[0-9]+)*$")
      string(REGEX REPLACE "\\.so(\\.[0-9]+)*$" ".a" archive "${file}")
      if(EXISTS "${archive}")
        set(${out} "${archive}" PARENT_SCOPE)
      endif()
    elseif(file MATCHES "\\.a$")
      set(${out} "${file}" PARENT_SCOPE)
    endif()
  endfunction()

  # LAPACK, BLAS and ATLAS call each other: one group of archives, rescanned
  # (LINK_GROUP, CMake 3.24), else the shared libraries.
  set(_lapack_archives)
  set(_lapack_missing FALSE)
  foreach(lib lapack blas f77blas atlas)
    find_file(_simucal_${lib}_archive lib${lib}.a PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib NO_DEFAULT_PATH)
    if(_simucal_${lib}_archive)
      list(APPEND _lapack_archives ${_simucal_${lib}_archive})
    else()
      set(_lapack_missing TRUE)
    endif()
  endforeach()
  # The runtimes behind those archives (LAPACK's gfortran and quadmath,
  # CHOLMOD's OpenMP): GCC's own archives when installed (libgfortran.a comes
  # with gfortran), else the shared libraries. Each shared one costs the
  # loader 0.2-0.4 ms at every start.
  function(_simucal_gcc_runtime name out)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${name}.a
                    OUTPUT_VARIABLE file OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(IS_ABSOLUTE "${file}" AND EXISTS "${file}")
      set(${out} "${file}" PARENT_SCOPE)
    else()
      set(${out} ${name} PARENT_SCOPE)
    endif()
  endfunction()
  _simucal_gcc_runtime(gfortran _simucal_gfortran)
  _simucal_gcc_runtime(quadmath _simucal_quadmath)
  _simucal_gcc_runtime(gomp _simucal_gomp)

  add_library(simucal_static_lapack INTERFACE IMPORTED)
  if(NOT _lapack_missing AND CMAKE_VERSION VERSION_GREATER_EQUAL 3.24)
    list(JOIN _lapack_archives "," _group)
    set_target_properties(simucal_static_lapack PROPERTIES
      INTERFACE_LINK_LIBRARIES "$<LINK_GROUP:RESCAN,${_group}>;${_simucal_gfortran};${_simucal_quadmath}")
  else()
    set_target_properties(simucal_static_lapack PROPERTIES INTERFACE_LINK_LIBRARIES "LAPACK::LAPACK")
  endif()

  # An item of a link interface, its targets replaced by their clones.
  function(_simucal_map_item item out)
    set(mapped "${item}")
    if(item MATCHES "^\\$<LINK_ONLY:(.+)>$")
      _simucal_map_item("${CMAKE_MATCH_1}" inner)
      set(mapped "$<LINK_ONLY:${inner}>")
    elseif(item STREQUAL "BLAS::BLAS" OR item STREQUAL "LAPACK::LAPACK" OR
           item MATCHES "/lib(lapack|blas|f77blas|atlas)\\.so$")
      set(mapped simucal_static_lapack)
    elseif(TARGET "${item}" AND "${item}" IN_LIST _simucal_static_targets)
      _simucal_clone_name("${item}" mapped)
    endif()
    set(${out} "${mapped}" PARENT_SCOPE)
  endfunction()

  foreach(target ${_simucal_static_targets})
    if(NOT TARGET ${target} OR target STREQUAL "BLAS::BLAS" OR target STREQUAL "LAPACK::LAPACK")
      continue()
    endif()
    _simucal_clone_name(${target} clone)
    set(location "")
    foreach(property IMPORTED_LOCATION_RELEASE IMPORTED_LOCATION IMPORTED_LOCATION_NONE)
      get_target_property(file ${target} ${property})
      if(file AND NOT location)
        set(location "${file}")
      endif()
    endforeach()
    _simucal_archive_of("${location}" archive)
    if(NOT archive)
      set(archive "${location}")  # no archive: the shared library, as before
    endif()
    add_library(${clone} UNKNOWN IMPORTED)
    set_target_properties(${clone} PROPERTIES IMPORTED_LOCATION "${archive}")
    foreach(property INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES
                     INTERFACE_COMPILE_DEFINITIONS INTERFACE_COMPILE_OPTIONS INTERFACE_COMPILE_FEATURES
                     INTERFACE_LINK_OPTIONS)
      get_target_property(value ${target} ${property})
      if(value)
        set_target_properties(${clone} PROPERTIES ${property} "${value}")
      endif()
    endforeach()
    get_target_property(links ${target} INTERFACE_LINK_LIBRARIES)
    set(mapped_links)
    if(links)
      foreach(item ${links})
        _simucal_map_item("${item}" mapped)
        list(APPEND mapped_links "${mapped}")
      endforeach()
      list(REMOVE_DUPLICATES mapped_links)
    endif()
    set_target_properties(${clone} PROPERTIES INTERFACE_LINK_LIBRARIES "${mapped_links}")
  endforeach()

  # What the shared libraries brought themselves: glog's unwinder, CHOLMOD's
  # METIS (Debian ships it shared only) and OpenMP, sqlite3's dl.
  # libunwind stays shared: Debian's libunwind.a also defines the _Unwind_*
  # functions C++ exceptions are thrown by, in place of libgcc_s's, and with
  # it linked every throw ended in std::terminate.
  if(TARGET unwind::unwind)
    set_property(TARGET simucal_static_glog__glog APPEND PROPERTY INTERFACE_LINK_LIBRARIES unwind::unwind)
  endif()
  if(TARGET simucal_static_SuiteSparse__CHOLMOD)
    find_library(SIMUCAL_METIS_LIBRARY NAMES metis libmetis.so.5)
    set_property(TARGET simucal_static_SuiteSparse__CHOLMOD APPEND PROPERTY INTERFACE_LINK_LIBRARIES
                 ${SIMUCAL_METIS_LIBRARY} ${_simucal_gomp})
  endif()
  if(TARGET simucal_static_SQLite__SQLite3)
    set_property(TARGET simucal_static_SQLite__SQLite3 APPEND PROPERTY INTERFACE_LINK_LIBRARIES
                 ${CMAKE_DL_LIBS} Threads::Threads m)
  endif()
endif()
