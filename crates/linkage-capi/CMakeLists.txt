# The C and C++ package of linkage-rs: builds the Rust library with cargo, installs it with its headers,
# a CMake package (find_package(linkage) -> linkage::linkage) and a pkg-config file, and runs the C and
# C++ tests with ctest. Install in one command: scripts/install-capi.sh [PREFIX] (docs/c-api.md).
# 3.20: find_program(... REQUIRED) and ctest --test-dir (scripts/test-capi.sh).
cmake_minimum_required(VERSION 3.20)
project(linkage VERSION 0.1.0 LANGUAGES C CXX)

include(GNUInstallDirs)
set(LINKAGE_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../..")
set(LINKAGE_CARGO_TARGET_DIR "${LINKAGE_ROOT}/target" CACHE PATH "cargo's target directory")
set(LINKAGE_LIB_DIR "${LINKAGE_CARGO_TARGET_DIR}/release")
set(LINKAGE_SHARED "${LINKAGE_LIB_DIR}/${CMAKE_SHARED_LIBRARY_PREFIX}linkage${CMAKE_SHARED_LIBRARY_SUFFIX}")
set(LINKAGE_STATIC "${LINKAGE_LIB_DIR}/${CMAKE_STATIC_LIBRARY_PREFIX}linkage${CMAKE_STATIC_LIBRARY_SUFFIX}")
# What the static library needs from the system (cargo's native-static-libs).
set(LINKAGE_STATIC_DEPS gcc_s util rt pthread m dl c)

find_program(CARGO cargo REQUIRED)
# cargo decides whether anything is to be rebuilt: run it on every build.
add_custom_target(linkage_cargo ALL
  COMMAND "${CARGO}" build --release --locked -p linkage-capi --target-dir "${LINKAGE_CARGO_TARGET_DIR}"
  WORKING_DIRECTORY "${LINKAGE_ROOT}"
  BYPRODUCTS "${LINKAGE_SHARED}" "${LINKAGE_STATIC}"
  COMMENT "cargo build --release -p linkage-capi"
  USES_TERMINAL)

add_library(linkage SHARED IMPORTED GLOBAL)
set_target_properties(linkage PROPERTIES
  IMPORTED_LOCATION "${LINKAGE_SHARED}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include")
add_dependencies(linkage linkage_cargo)
add_library(linkage::linkage ALIAS linkage)

add_library(linkage_static STATIC IMPORTED GLOBAL)
set_target_properties(linkage_static PROPERTIES
  IMPORTED_LOCATION "${LINKAGE_STATIC}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include"
  INTERFACE_LINK_LIBRARIES "${LINKAGE_STATIC_DEPS}")
add_dependencies(linkage_static linkage_cargo)
add_library(linkage::linkage_static ALIAS linkage_static)

# Install: libraries, headers, the CMake package and the pkg-config file.
install(FILES "${LINKAGE_SHARED}" "${LINKAGE_STATIC}" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(FILES include/linkage.h include/linkage.hpp DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/linkageConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/linkageConfig.cmake"
  INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/linkage"
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR CMAKE_INSTALL_LIBDIR)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/linkageConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/linkageConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/linkageConfigVersion.cmake"
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/linkage")
list(JOIN LINKAGE_STATIC_DEPS " -l" LINKAGE_PC_PRIVATE)
file(RELATIVE_PATH LINKAGE_PC_UP "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
configure_file(cmake/linkage.pc.in "${CMAKE_CURRENT_BINARY_DIR}/linkage.pc" @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/linkage.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")

# Tests, examples and the benchmark.
option(LINKAGE_BUILD_TESTS "build the C and C++ tests, the examples and the benchmark" ON)
if(LINKAGE_BUILD_TESTS)
  enable_testing()
  set(CMAKE_C_STANDARD 11)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(LINKAGE_TEST_DEFS
    "LINKAGE_DESIGNS=\"${LINKAGE_ROOT}/designs\""
    "LINKAGE_REFERENCE=\"${CMAKE_CURRENT_SOURCE_DIR}/tests/reference.txt\"")
  set(LINKAGE_WARNINGS -Wall -Wextra -Werror)

  add_executable(test_c c/tests/test_capi.c c/tests/count_malloc.c)
  target_link_libraries(test_c PRIVATE linkage::linkage m)
  target_compile_definitions(test_c PRIVATE ${LINKAGE_TEST_DEFS})
  target_compile_options(test_c PRIVATE ${LINKAGE_WARNINGS} -pedantic)
  add_test(NAME c_api COMMAND test_c)

  add_executable(test_cpp c/tests/test_capi.cpp c/tests/count_malloc.c)
  target_link_libraries(test_cpp PRIVATE linkage::linkage)
  target_compile_definitions(test_cpp PRIVATE ${LINKAGE_TEST_DEFS})
  target_compile_options(test_cpp PRIVATE ${LINKAGE_WARNINGS})
  add_test(NAME cpp_wrapper COMMAND test_cpp)

  # The same C test against the static library.
  add_executable(test_c_static c/tests/test_capi.c c/tests/count_malloc.c)
  target_link_libraries(test_c_static PRIVATE linkage::linkage_static)
  target_compile_definitions(test_c_static PRIVATE ${LINKAGE_TEST_DEFS})
  add_test(NAME c_api_static COMMAND test_c_static)

  add_executable(loop_1khz c/examples/loop_1khz.cpp)
  target_link_libraries(loop_1khz PRIVATE linkage::linkage)
  target_compile_definitions(loop_1khz PRIVATE ${LINKAGE_TEST_DEFS})
  target_compile_options(loop_1khz PRIVATE ${LINKAGE_WARNINGS})
  add_test(NAME loop_1khz COMMAND loop_1khz --seconds 0.2)

  add_executable(bench_capi c/bench/bench_capi.c)
  target_link_libraries(bench_capi PRIVATE linkage::linkage m)
  target_compile_definitions(bench_capi PRIVATE ${LINKAGE_TEST_DEFS})
  target_compile_options(bench_capi PRIVATE -O2)

  # A program outside this tree built against the installed package, by find_package and by pkg-config.
  add_test(NAME installed_package
    COMMAND "${CMAKE_COMMAND}" -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR} -DBINARY=${CMAKE_CURRENT_BINARY_DIR}
            -DDESIGN=${LINKAGE_ROOT}/designs/paper-2.toml -P "${CMAKE_CURRENT_SOURCE_DIR}/c/consumer/check.cmake")
endif()
