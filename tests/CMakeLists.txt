include(GoogleTest)

# Every program of the library's own tests (labels unit and format), to build in one go without the
# binaries (`cmake --build --preset asan --target mmm_library_tests` for a quick sanitizer check;
# scripts/test.sh builds everything).
add_custom_target(mmm_library_tests)

# mmm_test(NAME LABELS lib...): one GoogleTest program, its tests discovered, labelled for ctest -L.
function(mmm_test name labels)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE MMM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             MMM_TOOLS_DIR="$<TARGET_FILE_DIR:mmm-info>")
  gtest_discover_tests(${name} PROPERTIES LABELS "${labels}" DISCOVERY_TIMEOUT 120)
  if(labels STREQUAL "unit" OR labels STREQUAL "format")
    add_dependencies(mmm_library_tests ${name})
  endif()
endfunction()

mmm_test(test_core unit mmm_core)
mmm_test(test_container format mmm_info mmm_sfi mmm_plan)
mmm_test(test_samples format mmm_info mmm_sfi mmm_plan)
mmm_test(test_map unit mmm_world octomap octomath pcl_common pcl_io)
target_include_directories(test_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
mmm_test(test_world unit mmm_world octomap octomath)
target_include_directories(test_world SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
mmm_test(test_tools tool mmm_info mmm_sfi mmm_plan nlohmann_json::nlohmann_json)

# Tool tests run the binaries: build them first (the library's own tests, unit and format, run none).
add_dependencies(test_tools mmm-info mmm-world mmm-star mmm-frontier mmm-cluster mmm-viewpoint mmm-export mmm-merge mmm-plan mmm-sim mmm-render)
mmm_test(test_freespace unit mmm_freespace mmm_world)
mmm_test(test_star_tools tool mmm_core nlohmann_json::nlohmann_json assimp::assimp)
add_dependencies(test_star_tools mmm-info mmm-world mmm-star mmm-export)
# The Environment Library against brute force and CGAL (CGAL for the test's reference only).
mmm_test(test_frontier unit mmm_frontier mmm_world CGAL::CGAL)
mmm_test(test_frontier_tools tool mmm_core nlohmann_json::nlohmann_json assimp::assimp)
add_dependencies(test_frontier_tools mmm-info mmm-world mmm-star mmm-frontier mmm-export)
# Super Frontier Information: clustering against known answers and a dense eigensolve, viewpoints
# against the ground-truth map.
mmm_test(test_sfi unit mmm_sfi mmm_world)
mmm_test(test_sfi_tools tool mmm_core nlohmann_json::nlohmann_json assimp::assimp)
add_dependencies(test_sfi_tools mmm-info mmm-world mmm-star mmm-frontier mmm-cluster mmm-viewpoint mmm-export)
# Meetings: merge properties over random libraries, packets against the full merge.
mmm_test(test_merge unit mmm_merge mmm_world ZLIB::ZLIB)
mmm_test(test_merge_tools tool mmm_core nlohmann_json::nlohmann_json)
add_dependencies(test_merge_tools mmm-info mmm-world mmm-star mmm-frontier mmm-cluster mmm-viewpoint mmm-merge mmm-export)
# Planners against CBC's exact optimum (coinor-cbc) and brute force.
mmm_test(test_plan unit mmm_plan mmm_world)
# The README round (pipelines/world-round.sh) once per test run, as a ctest fixture: it is the pipeline
# test itself (the script checks the meeting with cmp), and the mmm-plan tool tests read its outputs
# (every gtest case is its own process: a fixture inside the test program would run the round each time).
# The script stops at the first failing step (set -e) and compares both robots' libraries with cmp.
set(MMM_ROUND_DIR "${CMAKE_CURRENT_BINARY_DIR}/fixtures/round")
add_test(NAME Pipelines.WorldRoundWithAMeeting
         COMMAND ${CMAKE_COMMAND} -E env MMM_BIN=$<TARGET_FILE_DIR:mmm-info> bash ${PROJECT_SOURCE_DIR}/pipelines/world-round.sh ${MMM_ROUND_DIR})
set_tests_properties(Pipelines.WorldRoundWithAMeeting PROPERTIES LABELS pipeline FIXTURES_SETUP round)
# Every stage's output twice, in other processes, compared byte for byte (tests/determinism.sh).
add_test(NAME Pipelines.EveryStageGivesTheSameBytesTwice
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/determinism.sh $<TARGET_FILE_DIR:mmm-info> ${MMM_ROUND_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/determinism)
set_tests_properties(Pipelines.EveryStageGivesTheSameBytesTwice PROPERTIES LABELS pipeline FIXTURES_REQUIRED round)
add_executable(test_plan_tools test_plan_tools.cpp)
target_link_libraries(test_plan_tools PRIVATE GTest::gtest_main mmm_map mmm_plan nlohmann_json::nlohmann_json)
target_include_directories(test_plan_tools PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_plan_tools PRIVATE MMM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MMM_TOOLS_DIR="$<TARGET_FILE_DIR:mmm-info>"
                                                   MMM_ROUND_DIR="${MMM_ROUND_DIR}")
gtest_discover_tests(test_plan_tools PROPERTIES LABELS tool FIXTURES_REQUIRED round DISCOVERY_TIMEOUT 120)
add_dependencies(test_plan_tools mmm-info mmm-world mmm-star mmm-frontier mmm-cluster mmm-viewpoint mmm-merge mmm-export mmm-plan)
# Exports read back by assimp's command line, PCL's PLY reader and Open3D (Debian's python3-open3d,
# for the system Python), on the round's outputs.
find_program(MMM_OPEN3D_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_executable(test_export_interop test_export_interop.cpp)
target_link_libraries(test_export_interop PRIVATE GTest::gtest_main mmm_core nlohmann_json::nlohmann_json pcl_common pcl_io)
target_include_directories(test_export_interop PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(test_export_interop SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_export_interop PRIVATE MMM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MMM_TOOLS_DIR="$<TARGET_FILE_DIR:mmm-info>"
                                                       MMM_ROUND_DIR="${MMM_ROUND_DIR}" MMM_OPEN3D_PYTHON="${MMM_OPEN3D_PYTHON}")
gtest_discover_tests(test_export_interop PROPERTIES LABELS tool FIXTURES_REQUIRED round DISCOVERY_TIMEOUT 120)
add_dependencies(test_export_interop mmm-info mmm-frontier mmm-export)
# mmm-render on libraries, polytopes, missions and routes: the round's outputs again.
add_executable(test_render_tools test_render_tools.cpp)
target_link_libraries(test_render_tools PRIVATE GTest::gtest_main mmm_core mmm_render nlohmann_json::nlohmann_json PNG::PNG)
target_include_directories(test_render_tools PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_render_tools PRIVATE MMM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MMM_TOOLS_DIR="$<TARGET_FILE_DIR:mmm-info>"
                                                     MMM_ROUND_DIR="${MMM_ROUND_DIR}")
gtest_discover_tests(test_render_tools PROPERTIES LABELS tool FIXTURES_REQUIRED round DISCOVERY_TIMEOUT 120)
add_dependencies(test_render_tools mmm-info mmm-export mmm-render)
# CBC on a paper-sized case, 10 minutes at most: run by hand (ctest -L slow), not by default.
mmm_test(test_plan_slow slow mmm_plan)
# The simulator against the ground truth: coverage, free trajectories, meetings by the protocol.
mmm_test(test_sim unit mmm_sim mmm_world)
mmm_test(test_sim_tools tool mmm_core nlohmann_json::nlohmann_json PNG::PNG)
add_dependencies(test_sim_tools mmm-info mmm-world mmm-star mmm-frontier mmm-cluster mmm-viewpoint mmm-merge mmm-plan mmm-sim mmm-render)

# cmake --install into a fresh prefix, then a downstream project built with find_package(mmm) and run.
add_test(NAME Install.DownstreamFindPackageBuildsAndRuns
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/downstream/check.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/downstream
                 "$<$<BOOL:${MMM_SANITIZE}>:-fsanitize=address,undefined>")
set_tests_properties(Install.DownstreamFindPackageBuildsAndRuns PROPERTIES LABELS tool)
