cmake_minimum_required(VERSION 3.25)
# C as well as CXX: PCL's io component fails to generate in a CXX-only project on Debian 12.
project(mmm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MMM_BUILD_TESTS "Build the tests" ON)
option(MMM_BUILD_BENCH "Build the benchmarks" ON)
option(MMM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(MMM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra)

# Dependencies, found the Debian way (DESIGN.md section 2). Eigen before CGAL.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(octomap REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
find_package(CGAL REQUIRED)
find_package(Qhull REQUIRED)
find_package(assimp REQUIRED)
find_package(CHOLMOD REQUIRED)
find_package(spectra 1.0 REQUIRED PATHS /usr/share/spectra/cmake)
find_package(nanoflann 1.4 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

include(GNUInstallDirs)
add_subdirectory(lib)
add_subdirectory(tools)

# The CMake package: find_package(mmm) in a downstream project (tests/downstream builds one).
include(CMakePackageConfigHelpers)
set(mmm_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/mmm)
install(EXPORT mmmTargets NAMESPACE mmm:: DESTINATION ${mmm_cmake_dir})
configure_package_config_file(cmake/mmmConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/mmmConfig.cmake
                              INSTALL_DESTINATION ${mmm_cmake_dir} PATH_VARS CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mmmConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mmmConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/mmmConfigVersion.cmake
              cmake/FindCHOLMOD.cmake DESTINATION ${mmm_cmake_dir})

if(MMM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(MMM_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
