# One static library per layer (DESIGN.md section 1); a layer links only layers below it.
# Heavy dependencies (OctoMap, PCL; CGAL later) are PRIVATE to the one layer that uses them.

add_library(mmm_core STATIC core/crc32.cpp core/file_io.cpp core/parse.cpp core/tool.cpp)
add_library(mmm::core ALIAS mmm_core)
target_include_directories(mmm_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_compile_definitions(mmm_core PUBLIC MMM_VERSION="${PROJECT_VERSION}")
target_link_libraries(mmm_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json CLI11::CLI11 PRIVATE ZLIB::ZLIB)

add_library(mmm_formats STATIC formats/container.cpp formats/records.cpp)
add_library(mmm::formats ALIAS mmm_formats)
target_link_libraries(mmm_formats PUBLIC mmm_core)

add_library(mmm_map STATIC map/voxel_grid.cpp map/map_io.cpp map/octomap_io.cpp map/pointcloud_io.cpp)
add_library(mmm::map ALIAS mmm_map)
target_link_libraries(mmm_map PUBLIC mmm_core PRIVATE octomap octomath pcl_common pcl_io)
target_include_directories(mmm_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})

add_library(mmm_world STATIC world/world.cpp)
add_library(mmm::world ALIAS mmm_world)
target_link_libraries(mmm_world PUBLIC mmm_map)

# What mmm-info reports: sits above formats and map, below nothing else.
add_library(mmm_info STATIC info/describe.cpp)
add_library(mmm::info ALIAS mmm_info)
target_link_libraries(mmm_info PUBLIC mmm_formats mmm_map)
