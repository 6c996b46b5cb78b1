# One thin main per binary: options, one library call, a report (lib/core/tool.hpp).
function(mmm_tool name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE mmm_tool ${ARGN})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # Its man page, from the same option definitions as --help (lib/core/man_page.hpp).
  set(page ${PROJECT_BINARY_DIR}/man/man1/${name}.1)
  add_custom_command(TARGET ${name} POST_BUILD
                     COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man/man1
                     COMMAND sh -c "\"$1\" --help-man > \"$2\"" sh $<TARGET_FILE:${name}> ${page}
                     VERBATIM)
  install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endfunction()

mmm_tool(mmm-info mmm_info)
mmm_tool(mmm-world mmm_world)
mmm_tool(mmm-star mmm_freespace)
mmm_tool(mmm-export mmm_export)
mmm_tool(mmm-frontier mmm_sfi)
mmm_tool(mmm-cluster mmm_sfi)
mmm_tool(mmm-viewpoint mmm_sfi)
mmm_tool(mmm-merge mmm_merge mmm_map)
mmm_tool(mmm-plan mmm_plan)
mmm_tool(mmm-sim mmm_sim mmm_world)
mmm_tool(mmm-render mmm_render mmm_plan)
