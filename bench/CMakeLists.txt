# Google Benchmark programs; results go into BENCHMARKS.md with the command that produced them.
function(mmm_bench name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARGN})
  target_compile_definitions(${name} PRIVATE MMM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

mmm_bench(bench_raycast mmm_world)
mmm_bench(bench_star mmm_freespace mmm_world)
mmm_bench(profile_star mmm_freespace)
mmm_bench(star_safety mmm_freespace)
target_include_directories(star_safety PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # safety_check.hpp: the tests' rule
mmm_bench(bench_library mmm_frontier mmm_world)
mmm_bench(bench_sfi mmm_sfi mmm_world)
mmm_bench(bench_merge mmm_merge mmm_world)
if(PCL_FOUND)  # (PCL is found for the tests; without them this comparison is left out)
  mmm_bench(bench_cloud_read mmm_map pcl_common pcl_io)
  target_include_directories(bench_cloud_read SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()

# A small driver, not Google Benchmark: bytes, not time (bench/bench_bandwidth.cpp says what it compares).
add_executable(bench_bandwidth bench_bandwidth.cpp)
target_link_libraries(bench_bandwidth PRIVATE mmm_merge mmm_world octomap octomath ZLIB::ZLIB)
target_include_directories(bench_bandwidth SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_compile_definitions(bench_bandwidth PRIVATE MMM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The meeting planner on the paper's three cases (a driver: costs and times in Markdown).
add_executable(bench_plan bench_plan.cpp)
target_link_libraries(bench_plan PRIVATE mmm_plan mmm_world)
