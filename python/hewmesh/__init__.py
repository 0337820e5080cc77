"""hewmesh from Python: 3D image -> HEWCVT-3D segmentation -> conforming multi-material tet/hex meshes
-> GHO interface smoothing -> quality improvement, on numpy arrays, nibabel images and meshio meshes.

The functions mirror the hewmesh command: segment, mesh_tet, mesh_hex, smooth, improve, check, quality
and run take the CLI's options as keyword arguments with its defaults, and return their data with the
report the CLI writes (a dict). Errors are hewmesh.Error subclasses with the CLI's messages: InputError
(exit 2: bad input, options or files), DeviceError (exit 3), InternalError (exit 70); Ctrl-C raises
KeyboardInterrupt. Volumes are hewmesh.Volume (data indexed [i, j, k], affine to RAS+ mm), meshes
hewmesh.Mesh (points, cells, materials). See docs/python.md.
"""
from ._hewmesh import DeviceError, Error, InputError, InternalError, __version__
from ._mesh import Mesh, read_mesh, write_mesh
from ._stages import RunResult, check, improve, mesh_hex, mesh_tet, quality, run, segment, segment_store, smooth
from ._volume import Volume, load_labels, load_volume, save_labels, save_volume

__all__ = [
    "DeviceError", "Error", "InputError", "InternalError", "Mesh", "RunResult", "Volume", "__version__", "check",
    "improve", "load_labels", "load_volume", "mesh_hex", "mesh_tet", "quality", "read_mesh", "run", "save_labels",
    "save_volume", "segment", "segment_store", "smooth", "write_mesh",
]
