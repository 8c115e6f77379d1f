# Every omnislam-* executable also appears in ${OMNISLAM_BIN_DIR} (a symlink
# refreshed by the omnislam-bin-links target), so the launcher, scripts and users find all
# services in one folder of the build tree, as in an installed tree.
function(omnislam_collect_executables dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  set(found "")
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "EXECUTABLE" AND t MATCHES "^omnislam-")
      list(APPEND found ${t})
    endif()
  endforeach()
  foreach(d IN LISTS subdirs)
    omnislam_collect_executables(${d} sub)
    list(APPEND found ${sub})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()

# One target, part of `all`, that refreshes the links after the executables
# are built (POST_BUILD commands must live in each target's own directory).
function(omnislam_link_executables_into_bin_dir)
  file(MAKE_DIRECTORY ${OMNISLAM_BIN_DIR})
  omnislam_collect_executables(${PROJECT_SOURCE_DIR} exes)
  set(cmds "")
  foreach(t IN LISTS exes)
    list(APPEND cmds COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:${t}>
         ${OMNISLAM_BIN_DIR}/$<TARGET_FILE_NAME:${t}>)
  endforeach()
  add_custom_target(omnislam-bin-links ALL ${cmds}
    COMMENT "linking the omnislam-* executables into ${OMNISLAM_BIN_DIR}" VERBATIM)
  if(exes)
    add_dependencies(omnislam-bin-links ${exes})
  endif()
endfunction()
