# The hewmesh Python package: the compiled _hewmesh (src/, pybind11) and the pure-Python hewmesh/
# around it (keyword arguments with the CLI's defaults, docstrings, numpy/nibabel/meshio/PyVista glue).
# In the build tree the package is build/python/hewmesh, so PYTHONPATH=build/python imports it;
# `cmake --install` puts it into the interpreter's site-packages (HEWMESH_PYTHON_INSTALL_DIR).
file(GLOB HEWMESH_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(_hewmesh MODULE NO_EXTRAS ${HEWMESH_PYTHON_SOURCES})
target_link_libraries(_hewmesh PRIVATE hewmesh::pipeline hewmesh::host hewmesh::engine nlohmann_json::nlohmann_json fmt::fmt)
set(HEWMESH_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/hewmesh)
set_target_properties(_hewmesh PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${HEWMESH_PYTHON_PACKAGE_DIR} CXX_VISIBILITY_PRESET hidden
                                          VISIBILITY_INLINES_HIDDEN ON)
hewmesh_warnings(_hewmesh)

# The pure-Python files, copied beside the module at build time.
file(GLOB HEWMESH_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hewmesh/*.py ${CMAKE_CURRENT_SOURCE_DIR}/hewmesh/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/hewmesh/py.typed)
set(copied "")
foreach(f IN LISTS HEWMESH_PYTHON_FILES)
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${HEWMESH_PYTHON_PACKAGE_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${HEWMESH_PYTHON_PACKAGE_DIR}/${name}
                     DEPENDS ${f} VERBATIM)
  list(APPEND copied ${HEWMESH_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(hewmesh_python_files DEPENDS ${copied})
add_dependencies(_hewmesh hewmesh_python_files)

execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                OUTPUT_VARIABLE hewmesh_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
set(HEWMESH_PYTHON_INSTALL_DIR "${hewmesh_platlib}" CACHE PATH "Where cmake --install puts the hewmesh package (the interpreter's site-packages)")
install(TARGETS _hewmesh LIBRARY DESTINATION ${HEWMESH_PYTHON_INSTALL_DIR}/hewmesh COMPONENT python)
install(FILES ${HEWMESH_PYTHON_FILES} DESTINATION ${HEWMESH_PYTHON_INSTALL_DIR}/hewmesh COMPONENT python)
