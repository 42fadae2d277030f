# Layers the build enforces (DEVELOPERS.md, "Layers the build enforces").
#
#   viab_target_includes(<target> <path>...)
#
# gives <target> an include root of its own, ${CMAKE_BINARY_DIR}/include/<target>, in which only
# the given paths of the source tree (folders such as `solver` or `sim/aircraft`, or single files
# such as `sim/control/closed_loop.h`) exist, as symbolic links under their own names: sources keep
# writing #include "solver/grid.h", and the project root is on no target's include path. The root
# is the target's PUBLIC include directory (PRIVATE for an executable, INTERFACE for an interface
# library), so a target sees the headers of itself and of what it links (PUBLIC links of those
# transitively), and an #include of any other layer fails to compile: "No such file or directory".
# tests/layers checks it (ctest -L layers).
#
# A path that another target names inside one of <target>'s folders belongs to that target only:
# viab_solver names `solver` and viab_solver_mpi `solver/mpi`, so viab_solver's root holds every
# entry of solver/ as its own link except mpi/. Those folders are globbed with CONFIGURE_DEPENDS:
# a file added there reconfigures the build on the next build. Every call is recorded; the roots
# are written once all CMakeLists.txt have run (a deferred call at the end of the top directory),
# when every path's owner is known.

include_guard(GLOBAL)
set_property(GLOBAL PROPERTY VIAB_INCLUDE_PATHS "")

function(viab_target_includes target)
  if(NOT ARGN)
    message(FATAL_ERROR "viab_target_includes(${target}): no path")
  endif()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    set(scope PRIVATE)
  elseif(type STREQUAL "INTERFACE_LIBRARY")
    set(scope INTERFACE)
  else()
    set(scope PUBLIC)
  endif()
  target_include_directories(${target} ${scope}
                             $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/include/${target}>)
  foreach(path IN LISTS ARGN)
    string(REGEX REPLACE "/+$" "" path "${path}")
    if(path STREQUAL "" OR IS_ABSOLUTE "${path}" OR path MATCHES "(^|/)\\.\\.?(/|$)")
      message(FATAL_ERROR "viab_target_includes(${target}): '${path}' is no relative path")
    endif()
    if(NOT EXISTS "${PROJECT_SOURCE_DIR}/${path}")
      message(FATAL_ERROR "viab_target_includes(${target}): ${PROJECT_SOURCE_DIR}/${path} not found")
    endif()
    set_property(GLOBAL APPEND PROPERTY VIAB_INCLUDE_PATHS "${target}=${path}")
  endforeach()
endfunction()

# Mirrors ${PROJECT_SOURCE_DIR}/<path> at <root>/<path>, leaving out <excluded> (paths inside it
# that belong to other targets): one link for the whole path when none lies inside it, otherwise a
# real folder with one link per entry, recursing into the entries that contain an excluded path.
function(_viab_mirror root path excluded)
  set(inside "")
  foreach(other IN LISTS excluded)
    string(FIND "${other}" "${path}/" at)
    if(at EQUAL 0)
      list(APPEND inside "${other}")
    endif()
  endforeach()
  get_filename_component(parent "${root}/${path}" DIRECTORY)
  file(MAKE_DIRECTORY "${parent}")
  if(NOT inside)
    file(CREATE_LINK "${PROJECT_SOURCE_DIR}/${path}" "${root}/${path}" SYMBOLIC)
    return()
  endif()
  file(MAKE_DIRECTORY "${root}/${path}")
  file(GLOB entries LIST_DIRECTORIES true CONFIGURE_DEPENDS
       RELATIVE "${PROJECT_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}/${path}/*")
  foreach(entry IN LISTS entries)
    if(entry IN_LIST inside)
      continue()
    endif()
    _viab_mirror("${root}" "${entry}" "${inside}")
  endforeach()
endfunction()

function(_viab_write_include_roots)
  get_property(claims GLOBAL PROPERTY VIAB_INCLUDE_PATHS)
  set(targets "")
  foreach(claim IN LISTS claims)
    string(REGEX MATCH "^[^=]+" target "${claim}")
    list(APPEND targets ${target})
  endforeach()
  list(REMOVE_DUPLICATES targets)
  foreach(target IN LISTS targets)
    set(root "${CMAKE_BINARY_DIR}/include/${target}")
    set(own "")
    set(others "")
    foreach(claim IN LISTS claims)
      string(REGEX REPLACE "^([^=]+)=(.*)$" "\\1;\\2" pair "${claim}")
      list(GET pair 0 owner)
      list(GET pair 1 path)
      if(owner STREQUAL target)
        list(APPEND own "${path}")
      else()
        list(APPEND others "${path}")
      endif()
    endforeach()
    list(SORT own)  # a folder before the paths inside it
    # Written afresh at every configure, so a path no longer named leaves no stale link.
    file(REMOVE_RECURSE "${root}")
    file(MAKE_DIRECTORY "${root}")
    foreach(path IN LISTS own)
      if(EXISTS "${root}/${path}" OR IS_SYMLINK "${root}/${path}")
        continue()  # inside another path of the same target, already mirrored
      endif()
      list(REMOVE_ITEM others "${path}")  # a path two targets name is visible to both
      _viab_mirror("${root}" "${path}" "${others}")
    endforeach()
  endforeach()
endfunction()

cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL _viab_write_include_roots)
