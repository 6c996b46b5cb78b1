# Google Benchmark programs; results go into BENCHMARKS.md with the command that produced them.
function(mmm_bench name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARGN})
  target_compile_definitions(${name} PRIVATE MMM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

mmm_bench(bench_raycast mmm_world)
mmm_bench(bench_star mmm_freespace mmm_world)
mmm_bench(profile_star mmm_freespace)
mmm_bench(bench_library mmm_frontier mmm_world)
mmm_bench(bench_sfi mmm_sfi mmm_world)
