# The interpreter, headers and pybind11 that the Python module (python/) is built for. Included by the
# top-level CMakeLists.txt before the libraries, since the module needs them position-independent.
#
# The interpreter is Debian's /usr/bin/python3 (where python3-numpy, -nibabel and -meshio live) before a
# pyenv or venv python3 earlier on PATH; set HEWMESH_PYTHON_EXECUTABLE to choose another. The module is
# built when that interpreter's headers (python3-dev) and pybind11 (pybind11-dev) are found, unless
# HEWMESH_BUILD_PYTHON is OFF; with HEWMESH_BUILD_PYTHON=ON and either missing, configuring fails.
find_program(HEWMESH_PYTHON_EXECUTABLE NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT HEWMESH_PYTHON_EXECUTABLE)
  find_program(HEWMESH_PYTHON_EXECUTABLE NAMES python3)
endif()
set(hewmesh_python_found FALSE)
if(HEWMESH_PYTHON_EXECUTABLE AND NOT (DEFINED HEWMESH_BUILD_PYTHON AND NOT HEWMESH_BUILD_PYTHON))
  set(Python_EXECUTABLE ${HEWMESH_PYTHON_EXECUTABLE})
  find_package(Python 3.8 QUIET COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 QUIET CONFIG)
    if(pybind11_FOUND)
      set(hewmesh_python_found TRUE)
    endif()
  endif()
endif()
option(HEWMESH_BUILD_PYTHON "Build the hewmesh Python module (needs python3-dev and pybind11-dev)" ${hewmesh_python_found})
if(HEWMESH_BUILD_PYTHON AND NOT hewmesh_python_found)
  message(FATAL_ERROR "HEWMESH_BUILD_PYTHON is ON but ${HEWMESH_PYTHON_EXECUTABLE} with its headers (python3-dev) and "
                      "pybind11 (pybind11-dev) were not found; install them (tools/install-deps.sh) or set it OFF")
endif()
if(HEWMESH_BUILD_PYTHON)
  message(STATUS "hewmesh Python module for ${Python_EXECUTABLE} (${Python_VERSION}), pybind11 ${pybind11_VERSION}")
  # The static libraries end up in a shared module. Static libraries need no symbol interposition, so
  # calls inside them stay inlinable as without -fPIC.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-semantic-interposition>)
else()
  message(STATUS "hewmesh Python module: not built (python3-dev or pybind11-dev not found, or HEWMESH_BUILD_PYTHON=OFF)")
endif()
