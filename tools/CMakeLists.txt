# One thin main per binary: options, one library call, a report (lib/core/tool.hpp).
function(mmm_tool name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

mmm_tool(mmm-info mmm_info)
mmm_tool(mmm-world mmm_world)
mmm_tool(mmm-star mmm_freespace)
mmm_tool(mmm-export mmm_export)
mmm_tool(mmm-frontier mmm_sfi)
mmm_tool(mmm-cluster mmm_sfi)
mmm_tool(mmm-viewpoint mmm_sfi)
