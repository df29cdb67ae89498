# Start-up (issue 18): before main, the dynamic loader maps and relocates
# every shared library a program needs. For simucal those were 28 (glog,
# gflags, yaml-cpp, zlib, sqlite3, and behind Ceres' static archive
# SuiteSparse, CXSparse, LAPACK, BLAS, ATLAS), 12 ms of CPU for every
# command on the development machine (`simucal --version`). Debian ships
# static archives beside most of them; linking those leaves libstdc++, libc,
# libm, libgfortran, libgomp, libmetis and libunwind: 7.6 ms. Off
# (-DSIMUCAL_STATIC_DEPS=OFF) links the shared libraries as before; the
# results are the same either way.
# Debian's archives are not position-independent, so the Python module (a
# shared object) cannot take them: with SIMUCAL_BUILD_PYTHON on (the
# default) the shared libraries are linked, as before issue 18 (3 ms more
# start-up a command).
if(SIMUCAL_BUILD_PYTHON)
  set(_simucal_static_default OFF)
else()
  set(_simucal_static_default ON)
endif()
option(SIMUCAL_STATIC_DEPS "Link the dependencies Debian ships as static archives statically (faster start-up; not with SIMUCAL_BUILD_PYTHON)" ${_simucal_static_default})
if(SIMUCAL_STATIC_DEPS AND SIMUCAL_BUILD_PYTHON)
  message(FATAL_ERROR "SIMUCAL_STATIC_DEPS needs -DSIMUCAL_BUILD_PYTHON=OFF: the Python module cannot link Debian's "
                      "static archives (not built with -fPIC)")
endif()

# The shared glog and gflags for the ROS 1 module, which must not take a
# static archive (built for executables) into a shared object.
get_target_property(SIMUCAL_GLOG_SHARED glog::glog IMPORTED_LOCATION_RELEASE)
get_target_property(SIMUCAL_GFLAGS_SHARED gflags IMPORTED_LOCATION_RELEASE)

if(SIMUCAL_STATIC_DEPS)
  # The archive beside a shared library file ("" when there is none).
  function(_simucal_archive_of file out)
    set(${out} "" PARENT_SCOPE)
    if(file MATCHES "\\.so(\\.[0-9]+)*$")
      string(REGEX REPLACE "\\.so(\\.[0-9]+)*$" ".a" archive "${file}")
      if(EXISTS "${archive}")
        set(${out} "${archive}" PARENT_SCOPE)
      endif()
    endif()
  endfunction()
  foreach(target gflags glog::glog yaml-cpp ZLIB::ZLIB SQLite::SQLite3 CXSparse::CXSparse SuiteSparse::AMD
                 SuiteSparse::CAMD SuiteSparse::CCOLAMD SuiteSparse::CHOLMOD SuiteSparse::COLAMD SuiteSparse::SPQR
                 SuiteSparse::Config)
    if(NOT TARGET ${target})
      continue()
    endif()
    foreach(property IMPORTED_LOCATION IMPORTED_LOCATION_RELEASE IMPORTED_LOCATION_NONE)
      get_target_property(file ${target} ${property})
      if(file)
        _simucal_archive_of("${file}" archive)
        if(archive)
          set_target_properties(${target} PROPERTIES ${property} "${archive}")
        endif()
      endif()
    endforeach()
  endforeach()
  # What the shared libraries brought themselves: glog's unwinder, CHOLMOD's
  # METIS (Debian ships it shared only) and OpenMP, sqlite3's dl, LAPACK's
  # Fortran run time. LAPACK, BLAS and ATLAS call each other: one group,
  # rescanned.
  set_property(TARGET glog::glog APPEND PROPERTY INTERFACE_LINK_LIBRARIES unwind::unwind)
  find_library(SIMUCAL_METIS_LIBRARY NAMES metis libmetis.so.5)
  set_property(TARGET SuiteSparse::CHOLMOD APPEND PROPERTY INTERFACE_LINK_LIBRARIES ${SIMUCAL_METIS_LIBRARY} gomp)
  set_property(TARGET SQLite::SQLite3 APPEND PROPERTY INTERFACE_LINK_LIBRARIES ${CMAKE_DL_LIBS} Threads::Threads m)
  get_target_property(_ceres_links Ceres::ceres INTERFACE_LINK_LIBRARIES)
  set(_lapack_archives)
  set(_lapack_shared)
  foreach(item ${_ceres_links})
    if(item MATCHES "/lib(lapack|blas|f77blas|atlas)\\.so$")
      _simucal_archive_of("${item}" archive)
      list(APPEND _lapack_shared "${item}")
      if(archive)
        list(APPEND _lapack_archives "${archive}")
      endif()
    endif()
  endforeach()
  list(LENGTH _lapack_shared _n_shared)
  list(LENGTH _lapack_archives _n_archives)
  if(_n_shared GREATER 0 AND _n_shared EQUAL _n_archives AND CMAKE_VERSION VERSION_GREATER_EQUAL 3.24)  # LINK_GROUP
    list(JOIN _lapack_archives "," _group)
    set_target_properties(BLAS::BLAS PROPERTIES INTERFACE_LINK_LIBRARIES "")
    set_target_properties(LAPACK::LAPACK PROPERTIES INTERFACE_LINK_LIBRARIES "$<LINK_GROUP:RESCAN,${_group}>;gfortran;quadmath")
    list(REMOVE_ITEM _ceres_links ${_lapack_shared})
    list(APPEND _ceres_links LAPACK::LAPACK)
    set_target_properties(Ceres::ceres PROPERTIES INTERFACE_LINK_LIBRARIES "${_ceres_links}")
  endif()
endif()
