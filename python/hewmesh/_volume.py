"""Volumes: numpy arrays with a voxel-to-world affine, nibabel images, and hewmesh's volume files."""
from __future__ import annotations

import os
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from . import _hewmesh
from ._util import input_error

PathLike = Union[str, "os.PathLike[str]"]


class Volume:
    """A 3-D image or label volume on a grid in world space.

    ``data`` is indexed ``[i, j, k]`` as nibabel's arrays are (i along the grid's x axis); hewmesh keeps x
    fastest, so the arrays it returns are Fortran-ordered views of its own memory (no copy).
    ``affine`` maps a voxel index (i, j, k, 1) to millimetres in RAS+ world space, as nibabel's
    ``img.affine``; ``spacing`` is the length of its three columns. ``sform_code`` and ``qform_code`` are
    the NIfTI codes written with it (0: unknown).
    """

    __slots__ = ("data", "affine", "sform_code", "qform_code")

    def __init__(self, data: Any, affine: Any = None, *, spacing: Optional[Sequence[float]] = None,
                 origin: Optional[Sequence[float]] = None, sform_code: int = 0, qform_code: int = 0):
        self.data = np.asanyarray(data)
        self.affine = _affine(affine, spacing, origin)
        self.sform_code = int(sform_code)
        self.qform_code = int(qform_code)

    @property
    def shape(self) -> Tuple[int, ...]:
        return tuple(self.data.shape)

    @property
    def spacing(self) -> Tuple[float, float, float]:
        """Voxel size in mm along i, j, k (the lengths of the affine's columns)."""
        return tuple(float(np.linalg.norm(self.affine[:3, c])) for c in range(3))  # type: ignore[return-value]

    def to_nibabel(self) -> Any:
        """A nibabel Nifti1Image of the same data, affine and codes (no copy of the data)."""
        import nibabel as nib

        img = nib.Nifti1Image(self.data, self.affine)
        img.header.set_sform(self.affine, code=self.sform_code or 1)
        img.header.set_qform(self.affine, code=self.qform_code or 1)
        return img

    @classmethod
    def from_nibabel(cls, img: Any) -> "Volume":
        """The image's data (nibabel's scaling applied) and affine."""
        data = np.asanyarray(img.dataobj)
        return cls(_squeeze_3d(data, "image"), img.affine, sform_code=_code(img, "sform_code"),
                   qform_code=_code(img, "qform_code"))

    def __array__(self, dtype: Any = None) -> np.ndarray:
        return np.asarray(self.data, dtype=dtype)

    def __repr__(self) -> str:
        sp = ", ".join(f"{s:.4g}" for s in self.spacing)
        return f"Volume(shape={self.shape}, dtype={self.data.dtype}, spacing=({sp}) mm)"


def _affine(affine: Any, spacing: Optional[Sequence[float]], origin: Optional[Sequence[float]]) -> np.ndarray:
    if affine is not None:
        a = np.array(affine, dtype=np.float64)
        if a.shape != (4, 4):
            raise input_error("the affine must be a 4x4 voxel-to-world matrix (mm)")
        if spacing is not None and not np.allclose([np.linalg.norm(a[:3, c]) for c in range(3)], spacing, rtol=1e-6):
            raise input_error("spacing disagrees with the affine's column lengths; give one of them")
        return a
    a = np.eye(4)
    if spacing is not None:
        sp = np.asarray(spacing, dtype=np.float64).reshape(-1)
        if sp.shape != (3,) or not np.all(sp > 0):
            raise input_error("spacing must be three positive voxel sizes in mm")
        a[[0, 1, 2], [0, 1, 2]] = sp
    if origin is not None:
        a[:3, 3] = np.asarray(origin, dtype=np.float64).reshape(3)
    return a


def _code(img: Any, key: str) -> int:
    try:
        return int(img.header[key])
    except Exception:
        return 0


def _squeeze_3d(data: np.ndarray, name: str) -> np.ndarray:
    while data.ndim > 3 and data.shape[-1] == 1:
        data = data[..., 0]
    if data.ndim == 4:
        raise input_error(f"{name}: a 4-D image of {data.shape[3]} volumes; pick one "
                                  "(img.slicer[..., k], or hewmesh.load_volume(path, volume=k))")
    return data


def _is_nibabel(obj: Any) -> bool:
    return hasattr(obj, "affine") and hasattr(obj, "dataobj") and hasattr(obj, "header")


def volume_tuple(image: Any, spacing: Any = None, affine: Any = None, name: str = "image") -> tuple:
    """(data, affine, sform, qform, slope, inter) for the extension: a Volume, a nibabel image (its stored
    values and scaling, as hewmesh's NIfTI reader scales them), or an array with spacing/affine."""
    if isinstance(image, (str, os.PathLike)):
        image = load_volume(image)
    if isinstance(image, Volume):
        if spacing is not None or affine is not None:
            raise input_error(f"{name}: a Volume carries its own geometry; give spacing/affine only with an array")
        return (_squeeze_3d(image.data, name), image.affine, image.sform_code, image.qform_code, 1.0, 0.0)
    if _is_nibabel(image):
        if spacing is not None or affine is not None:
            raise input_error(f"{name}: a nibabel image carries its own geometry; give spacing/affine only with an array")
        data, slope, inter = _stored(image)
        return (_squeeze_3d(data, name), np.asarray(image.affine, dtype=np.float64), _code(image, "sform_code"),
                _code(image, "qform_code"), slope, inter)
    data = np.asanyarray(image)
    return (_squeeze_3d(data, name), _affine(affine, spacing, None), 0, 0, 1.0, 0.0)


def _stored(img: Any) -> Tuple[np.ndarray, float, float]:
    """The image's stored values and the scaling that gives its intensities (1, 0 when none)."""
    proxy = img.dataobj
    try:
        from nibabel.arrayproxy import is_proxy
    except ImportError:  # pragma: no cover
        is_proxy = None
    if is_proxy is not None and is_proxy(proxy) and hasattr(proxy, "get_unscaled"):
        slope = float(getattr(proxy, "slope", 1.0))
        inter = float(getattr(proxy, "inter", 0.0))
        if not np.isfinite(slope) or slope == 0:
            slope, inter = 1.0, 0.0
        if not np.isfinite(inter):
            inter = 0.0
        return np.asanyarray(proxy.get_unscaled()), slope, inter
    return np.asanyarray(proxy), 1.0, 0.0


def labels_tuple(labels: Any, spacing: Any = None, affine: Any = None, name: str = "labels") -> tuple:
    """(data, affine, sform, qform) of a label volume, a nibabel label image, an integer array or a path."""
    if isinstance(labels, (str, os.PathLike)):
        return _hewmesh.load_labels(os.fspath(labels), None, None, None, None)
    data, aff, sform, qform, slope, inter = volume_tuple(labels, spacing, affine, name)
    if slope != 1.0 or inter != 0.0:
        data = np.asanyarray(labels.dataobj)  # scaled labels: nibabel's values, checked for integers below
    return (data, aff, sform, qform)


def wrap(t: tuple) -> Volume:
    data, affine, sform, qform = t
    v = Volume.__new__(Volume)
    v.data, v.affine, v.sform_code, v.qform_code = data, affine, int(sform), int(qform)
    return v


def load_volume(path: PathLike, *, dims: Any = None, type: Optional[str] = None, spacing: Any = None,
                volume: Optional[int] = None) -> Volume:
    """Read an image as hewmesh's commands read it: NIfTI (.nii, .nii.gz, .hdr/.img), NRRD (.nrrd, .nhdr),
    MetaImage (.mha, .mhd) or headerless raw (give dims, type and spacing).

    Returns a Volume of float32 intensities (NIfTI scl_slope/scl_inter applied) in RAS+ world space;
    the array is a view of the reader's own memory (no copy).

    dims     headerless raw input: voxels per axis, (NX, NY, NZ) or "NX,NY,NZ" (x fastest)
    type     headerless raw input: voxel type, uint8, int8, uint16le/be, int16le/be, uint32le/be,
             int32le/be, float32le/be, float64le/be (.rawb defaults to uint8)
    spacing  headerless raw input: voxel size in mm, (SX, SY, SZ) or "SX,SY,SZ" (default 1,1,1)
    volume   4-D input: which volume to read (0-based)
    Raises InputError naming the file and what was expected.
    """
    t, _source, _info = _hewmesh.load_volume(os.fspath(path), _csv(dims), type, _csv(spacing), volume, False)
    return wrap(t)


def load_labels(path: PathLike, *, dims: Any = None, type: Optional[str] = None, spacing: Any = None,
                volume: Optional[int] = None) -> Volume:
    """Read an integer-valued image as uint16 labels (as hewmesh mesh reads LABELS); InputError on
    non-integer, negative or > 65535 values, naming the first."""
    return wrap(_hewmesh.load_labels(os.fspath(path), _csv(dims), type, _csv(spacing), volume))


def save_labels(labels: Any, path: PathLike, *, spacing: Any = None, affine: Any = None) -> None:
    """Write labels as NIfTI-1 (.nii or .nii.gz; uint8 when the largest label is at most 255, else uint16)
    with the grid's affine as both sform and qform, as hewmesh segment writes them; atomically.

    labels: a Volume, a nibabel image or an integer array (with spacing or affine).
    """
    _hewmesh.save_labels(labels_tuple(labels, spacing, affine), os.fspath(path))


def save_volume(image: Any, path: PathLike, *, spacing: Any = None, affine: Any = None) -> None:
    """Write an image by extension, as hewmesh convert does: .nii, .nii.gz, .nrrd, .nhdr, .mha, .mhd. The
    stored type is the array's when every value fits it exactly, else float32; atomically."""
    _hewmesh.save_volume(volume_tuple(image, spacing, affine), os.fspath(path), None)


def _csv(v: Any) -> Optional[str]:
    if v is None or isinstance(v, str):
        return v
    return ",".join(str(x) for x in v)
