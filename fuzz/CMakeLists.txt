# libFuzzer harnesses for every reader (fuzz/README.md). Built only with -DMMM_FUZZ=ON and Clang (the
# fuzz preset): the whole library is then compiled with coverage instrumentation, AddressSanitizer and
# UndefinedBehaviorSanitizer, and each harness links libFuzzer's main. `ctest -L fuzz` runs each for
# MMM_FUZZ_SECONDS (default 60) from its seed corpus.
add_custom_target(mmm_fuzzers)

set(mmm_samples ${PROJECT_SOURCE_DIR}/formats/samples)
set(mmm_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds)

# mmm_fuzzer(NAME SOURCE "SEED GLOBS" lib...): one harness, and its ctest entry Fuzz.NAME.
function(mmm_fuzzer name source seeds)
  if(NOT TARGET fuzz_${source})
    add_executable(fuzz_${source} fuzz_${source}.cpp)
    target_link_libraries(fuzz_${source} PRIVATE ${ARGN})
    target_link_options(fuzz_${source} PRIVATE -fsanitize=fuzzer)
    add_dependencies(mmm_fuzzers fuzz_${source})
  endif()
  add_test(NAME Fuzz.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${source}>
                   ${CMAKE_CURRENT_BINARY_DIR}/runs/${name} ${seeds})
  # The run's own length plus libFuzzer's start and the seed corpus's first pass.
  set_tests_properties(Fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 900)
endfunction()

mmm_fuzzer(container container "${mmm_samples}/*.mmm" mmm_formats mmm_plan)
mmm_fuzzer(polytope polytope "${mmm_samples}/polytope.mmm;${mmm_samples}/stream.mmm" mmm_freespace)
mmm_fuzzer(library library "${mmm_samples}/library*.mmm" mmm_frontier)
mmm_fuzzer(packet packet "${mmm_samples}/packet*.mmm" mmm_freespace)
mmm_fuzzer(mission mission "${mmm_samples}/mission.mmm;${mmm_samples}/route.mmm" mmm_plan)
mmm_fuzzer(describe describe "${mmm_samples}/*.mmm" mmm_info)

add_executable(fuzz_robots_json fuzz_json.cpp)
target_link_libraries(fuzz_robots_json PRIVATE mmm_plan)
add_executable(fuzz_instance_json fuzz_json.cpp)
target_link_libraries(fuzz_instance_json PRIVATE mmm_plan)
target_compile_definitions(fuzz_instance_json PRIVATE MMM_FUZZ_INSTANCE)
add_executable(fuzz_blocked_legs fuzz_json.cpp)
target_link_libraries(fuzz_blocked_legs PRIVATE mmm_plan)
target_compile_definitions(fuzz_blocked_legs PRIVATE MMM_FUZZ_LEGS)
foreach(kind ply pcd octomap)
  add_executable(fuzz_map_${kind} fuzz_map.cpp)
  target_link_libraries(fuzz_map_${kind} PRIVATE mmm_map)
endforeach()
target_compile_definitions(fuzz_map_ply PRIVATE MMM_FUZZ_MAP_NAME="fuzz.ply")
target_compile_definitions(fuzz_map_pcd PRIVATE MMM_FUZZ_MAP_NAME="fuzz.pcd")
target_compile_definitions(fuzz_map_octomap PRIVATE MMM_FUZZ_MAP_NAME="fuzz.bt")
foreach(t robots_json instance_json blocked_legs map_ply map_pcd map_octomap)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  add_dependencies(mmm_fuzzers fuzz_${t})
endforeach()
mmm_fuzzer(robots_json robots_json "${mmm_seeds}/robots/*.json")
mmm_fuzzer(instance_json instance_json "${mmm_seeds}/instance/*.json")
mmm_fuzzer(blocked_legs blocked_legs "${mmm_seeds}/legs/*.txt")
mmm_fuzzer(map_ply map_ply "${mmm_seeds}/map/*.ply")
mmm_fuzzer(map_pcd map_pcd "${mmm_seeds}/map/*.pcd")
mmm_fuzzer(map_octomap map_octomap "${mmm_seeds}/map/*.bt;${mmm_seeds}/map/*.ot")
