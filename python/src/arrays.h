// numpy arrays <-> the engine's volumes and meshes.
//
// Volumes: a 3-D array indexed [i, j, k] as nibabel's (i along x, the fastest axis of hewmesh's layout),
// of uint8, int8, uint16, int16, uint32, int32, float32 or float64 (the types the readers read) or
// uint64, int64, bool, in either byte order and any memory order (C, Fortran or strided). It is copied once into the engine's float voxels, x fastest, converting the type in the same
// pass; with slope/inter the stored values are scaled exactly as the NIfTI reader scales them. affine is
// the voxel-to-world transform in mm (RAS+, nibabel's img.affine); the grid's spacing is its columns'
// lengths. Labels the same, into uint16, refused (Error InvalidInput naming `name`) when a voxel is not
// an integer in 0..65535, as io::read_labels refuses a file.
// Outputs are zero-copy: the engine's vectors move into an owner that the returned arrays keep alive,
// volumes as Fortran-ordered (nx, ny, nz) arrays, meshes as (#V, 3) float64 points, (#C, 4|8) int32
// cells and (#C,) uint16 materials.
// Meshes from arrays are copied and checked first (shapes, finite points, cell indices in range), so
// that no engine function sees an index outside the points: Error(InvalidInput) naming `name`.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

namespace hewmesh::python {

namespace py = pybind11;

// The grid of a (nx, ny, nz) array with this affine (a 4x4 array-like) and NIfTI xform codes.
Grid grid_from(const py::array& data, const py::object& affine, int sform_code, int qform_code, const std::string& name);

Volume volume_from_array(const py::array& data, const Grid& grid, double slope, double inter, const std::string& name);
LabelVolume labels_from_array(const py::array& data, const Grid& grid, const std::string& name);

// Zero-copy arrays over v's voxels (v is moved into their owner) and the grid's affine as a new array.
py::array volume_array(Volume&& v);
py::array labels_array(LabelVolume&& v);
py::array affine_array(const Grid& g);

// (points, cells, materials) arrays over the mesh (moved into their owner).
py::tuple tet_mesh_arrays(TetMesh&& m);
py::tuple hex_mesh_arrays(HexMesh&& m);

// A mesh from (#V, 3) points, (#C, 4) or (#C, 8) cells and (#C,) materials (None: all 1).
TetMesh tet_mesh_from(const py::array& points, const py::array& cells, const py::object& materials, const std::string& name);
HexMesh hex_mesh_from(const py::array& points, const py::array& cells, const py::object& materials, const std::string& name);

}  // namespace hewmesh::python
