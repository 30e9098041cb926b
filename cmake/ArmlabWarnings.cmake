# Warnings as errors on the project's own targets only; third-party headers come in as SYSTEM.
function(armlab_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wno-unused-parameter -Werror)
endfunction()
