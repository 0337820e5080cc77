# Warnings on and clean for every hewmesh target (not for third-party headers, which are -isystem).
function(hewmesh_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local -Wno-missing-field-initializers)
endfunction()
