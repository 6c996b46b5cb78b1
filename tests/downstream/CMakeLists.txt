# A downstream project built against an installed mmm (tests/downstream/check.sh): what a user's
# own CMake project writes to use the library.
cmake_minimum_required(VERSION 3.25)
project(mmm_downstream LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(mmm 0.1 REQUIRED)
add_executable(count_frontiers count_frontiers.cpp)
target_link_libraries(count_frontiers PRIVATE mmm::frontier)
