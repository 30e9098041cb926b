# Each library publishes exactly its own folder, under its root-relative name: armlab_model
# publishes build/include/armlab_model/engine/model (a symbolic link to engine/model), so
# `#include "engine/model/model.h"` resolves in a target only when that target links
# armlab_model. A file cannot include what its target does not link; tests/layer_rules.cmake
# checks the arrows between folders as well (the rooms table of ARCHITECTURE.md).
function(armlab_publish target folder)
  set(stage ${CMAKE_BINARY_DIR}/include/${target})
  get_filename_component(parent ${stage}/${folder} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  if(NOT IS_SYMLINK ${stage}/${folder})
    file(CREATE_LINK ${ARMLAB_SOURCE_DIR}/${folder} ${stage}/${folder} SYMBOLIC)
  endif()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${stage})
  else()
    target_include_directories(${target} PUBLIC ${stage})
  endif()
endfunction()
