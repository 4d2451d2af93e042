cmake_minimum_required(VERSION 3.20)
project(msvio VERSION 0.1.0 LANGUAGES CXX)

# msvio: multi-sensor visual-inertial odometry. See README.md and docs/architecture.md.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MSVIO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MSVIO_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(MSVIO_WERROR "Treat warnings in project sources as errors" ON)
option(MSVIO_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MSVIO_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang; scripts/fuzz.sh)" OFF)
set(MSVIO_TEST_TIMEOUT 600 CACHE STRING "Default per-test timeout [s] (sanitizer builds raise it)")
option(MSVIO_SANITIZE_THREAD "Build with ThreadSanitizer (scripts/sanitize.sh)" OFF)
if(MSVIO_SANITIZE AND MSVIO_SANITIZE_THREAD)
  message(FATAL_ERROR "MSVIO_SANITIZE (ASan+UBSan) and MSVIO_SANITIZE_THREAD (TSan) cannot be combined")
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

include(GNUInstallDirs)
include(cmake/MsvioHelpers.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video calib3d features2d)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

if(MSVIO_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MSVIO_BUILD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation and sanitizers for all project code the targets link.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Modules in dependency order: a module may depend only on modules listed before it.
set(MSVIO_MODULES core sensors io imu eval sim backend frontend init selection depth aux odom pipeline calib)
foreach(module IN LISTS MSVIO_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
endforeach()

# The umbrella target: link msvio::msvio to get every module.
get_property(MSVIO_MODULE_TARGETS GLOBAL PROPERTY MSVIO_MODULE_TARGETS)
add_library(msvio INTERFACE)
add_library(msvio::msvio ALIAS msvio)
target_link_libraries(msvio INTERFACE ${MSVIO_MODULE_TARGETS})
install(TARGETS msvio EXPORT msvioTargets)

add_subdirectory(apps/msvio)
if(MSVIO_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

if(MSVIO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(MSVIO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Installation: headers, libraries and a CMake package so that find_package(msvio) works.
install(DIRECTORY include/msvio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT msvioTargets NAMESPACE msvio:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/msvio)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/msvioConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/msvioConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/msvio)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/msvioConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/msvioConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/msvioConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/msvio)
