# niftilib (Debian libnifti2-dev). Debian 12's NIFTIConfig.cmake points at /usr/lib/libznz.so.3.0.0,
# which the package installs under the multiarch directory, so find_package(NIFTI CONFIG) fails there;
# this finds the headers and libraries directly. Defines hewmesh::nifti (NIfTI-1 and NIfTI-2 I/O + znz).
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(NIFTIIO_LIBRARY niftiio REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
if(NOT TARGET hewmesh::nifti)
  add_library(hewmesh::nifti INTERFACE IMPORTED)
  set_target_properties(hewmesh::nifti PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${NIFTI_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${NIFTI2_LIBRARY};${NIFTIIO_LIBRARY};${ZNZ_LIBRARY};ZLIB::ZLIB;m")
endif()
set(NiftiLib_FOUND TRUE)
