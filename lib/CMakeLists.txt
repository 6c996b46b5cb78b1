# One static library per layer (DESIGN.md section 1); a layer links only layers below it.
# Heavy dependencies (OctoMap, CGAL, Qhull) are PRIVATE to the one layer that uses them.

add_library(mmm_core STATIC core/crc32.cpp core/file_io.cpp core/json_input.cpp core/parse.cpp)
add_library(mmm::core ALIAS mmm_core)
target_include_directories(mmm_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_compile_definitions(mmm_core PUBLIC MMM_VERSION="${PROJECT_VERSION}")
target_link_libraries(mmm_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)

# The tool skeleton (core/tool.hpp), its options over CLI11 (core/options.hpp) and man pages: a
# library of their own that only the binaries link, so that CLI11 (PRIVATE here, and compiled in
# these three files alone) stays out of everything else, the library's tests included.
add_library(mmm_tool STATIC core/tool.cpp core/options.cpp core/man_page.cpp core/huge_page_malloc.cpp)
add_library(mmm::tool ALIAS mmm_tool)
target_link_libraries(mmm_tool PUBLIC mmm_core PRIVATE CLI11::CLI11)

add_library(mmm_formats STATIC formats/container.cpp formats/records.cpp formats/packet.cpp)
# Sender and receiver must compute the packed form's predictions (records.cpp's sampling pattern,
# packet.cpp's range and refinement guesses) to the same bits on any machine: no contraction into FMA.
set_source_files_properties(formats/records.cpp formats/packet.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
add_library(mmm::formats ALIAS mmm_formats)
target_link_libraries(mmm_formats PUBLIC mmm_core PRIVATE ZLIB::ZLIB)

# The point-cloud readers are our own (pcd_reader.cpp, ply_reader.cpp): PCL's trust their headers
# and crash on inputs our fuzzers found. PCL stays in the tests, as the second reader of real clouds.
add_library(mmm_map STATIC map/voxel_grid.cpp map/cast_rays.cpp map/flood_free.cpp map/map_io.cpp map/octomap_io.cpp map/pointcloud_io.cpp map/pcd_reader.cpp map/ply_reader.cpp)
add_library(mmm::map ALIAS mmm_map)
# The ray lanes' kernel is compiled for AVX2. No contraction in that file, so that a ray starts from
# the same numbers as VoxelGrid::castRay (bit for bit) whatever the target: AVX-512's brings FMA.
set_source_files_properties(map/cast_rays.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_link_libraries(mmm_map PUBLIC mmm_core PRIVATE octomap octomath)
target_include_directories(mmm_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})

add_library(mmm_world STATIC world/world.cpp)
add_library(mmm::world ALIAS mmm_world)
target_link_libraries(mmm_world PUBLIC mmm_map)


# Star-convex free space (paper III-A). CGAL is PRIVATE to convex_hull.cpp's target: it exports
# -frounding-math, which nothing else should inherit.
add_library(mmm_freespace STATIC freespace/cast_polytope.cpp freespace/star_convex_polytope.cpp freespace/convex_hull.cpp freespace/convex_hull_quickhull.cpp freespace/convex_hull_qhull.cpp)
add_library(mmm::freespace ALIAS mmm_freespace)
target_link_libraries(mmm_freespace PUBLIC mmm_formats mmm_map PRIVATE CGAL::CGAL Qhull::qhull_r)

# Frontier facets, MeshTable and the Environment Library (paper III-B); nanoflann (the k-d tree over
# polytope origins) stays inside environment_library.cpp.
add_library(mmm_frontier STATIC frontier/frontier_rule.cpp frontier/mesh_table.cpp frontier/environment_library.cpp)
add_library(mmm::frontier ALIAS mmm_frontier)
target_link_libraries(mmm_frontier PUBLIC mmm_freespace PRIVATE nanoflann::nanoflann)

# Super Frontier Information (paper III-C, III-D): clustering (Spectra, CHOLMOD, nanoflann, all
# PRIVATE to frontier_clustering.cpp's layer) and viewpoints.
add_library(mmm_sfi STATIC sfi/frontier_clustering.cpp sfi/viewpoints.cpp sfi/super_frontier_information.cpp)
add_library(mmm::sfi ALIAS mmm_sfi)
target_link_libraries(mmm_sfi PUBLIC mmm_frontier PRIVATE Spectra::Spectra SuiteSparse::CHOLMOD nanoflann::nanoflann)

# Meetings (paper IV-A): merging libraries and packets, the SFI refreshed.
add_library(mmm_merge STATIC merge/library_merge.cpp)
add_library(mmm::merge ALIAS mmm_merge)
target_link_libraries(mmm_merge PUBLIC mmm_sfi)

# Planning (paper IV-B to IV-D): the pose graph, the meeting planner, lonely routes; mission and route files.
add_library(mmm_plan STATIC plan/routing.cpp plan/pose_graph.cpp plan/mission.cpp plan/plan_library.cpp)
add_library(mmm::plan ALIAS mmm_plan)
target_link_libraries(mmm_plan PUBLIC mmm_sfi PRIVATE nlohmann_json::nlohmann_json)

# Exports for viewers: our PLY writer, assimp for OBJ and glTF (PRIVATE: only this layer sees it).
add_library(mmm_export STATIC export/mesh_export.cpp export/assimp_export.cpp export/route_lines.cpp)
add_library(mmm::export ALIAS mmm_export)
target_link_libraries(mmm_export PUBLIC mmm_frontier mmm_plan PRIVATE assimp::assimp)

# What mmm-info reports: a reporting layer over formats, map and freespace (it rebuilds meshes to count them).
add_library(mmm_info STATIC info/describe.cpp)
add_library(mmm::info ALIAS mmm_info)
target_link_libraries(mmm_info PUBLIC mmm_formats mmm_map mmm_freespace mmm_plan)

# The multi-robot simulator (paper IV-A, V-A): robots with their own libraries, the mission protocol.
add_library(mmm_sim STATIC sim/coverage.cpp sim/frontier_assignment.cpp sim/simulator.cpp)
add_library(mmm::sim ALIAS mmm_sim)
target_link_libraries(mmm_sim PUBLIC mmm_merge mmm_plan)

# Pictures of simulated runs (mmm-render): SVG by hand, PNG through libpng.
add_library(mmm_render STATIC render/canvas.cpp render/run_picture.cpp render/mesh_picture.cpp)
add_library(mmm::render ALIAS mmm_render)
target_link_libraries(mmm_render PUBLIC mmm_core mmm_export nlohmann_json::nlohmann_json PRIVATE PNG::PNG)

# Installed: every layer (static), exported as mmm::<layer> for find_package(mmm), and the headers
# under include/mmm, where the layers' own includes ("core/error.hpp") find each other.
set(mmm_layers core tool formats map world freespace frontier sfi merge plan export info sim render)
foreach(layer IN LISTS mmm_layers)
  set_target_properties(mmm_${layer} PROPERTIES EXPORT_NAME ${layer})
endforeach()
target_include_directories(mmm_core PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/mmm>)
list(TRANSFORM mmm_layers PREPEND mmm_ OUTPUT_VARIABLE mmm_layer_targets)
install(TARGETS ${mmm_layer_targets} EXPORT mmmTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mmm FILES_MATCHING PATTERN "*.hpp")
