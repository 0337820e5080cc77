"""Every stage of hewmesh as a function with the CLI's options as keyword arguments.

Each returns its data and the report the CLI writes with --report/--json, as a dict. Long calls release
the GIL, report progress to `progress(stage, fraction, detail)` when given, and stop with
KeyboardInterrupt on Ctrl-C (at the engine's next safe point: between iterations, between stages).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

from . import _hewmesh
from ._mesh import Mesh, mesh_tuple, wrap as _wrap_mesh
from ._util import bias_mode, device as _device, input_error, on_off
from ._volume import Volume, labels_tuple, load_labels, load_volume, volume_tuple, wrap as _wrap_volume

Progress = Optional[Callable[[str, float, str], Any]]
Report = Dict[str, Any]


def segment(image: Any, *, classes: int = 4, method: str = "hewcvt", lambda_: Optional[float] = None, omega: int = 1,
            seed: Optional[int] = None, random_candidates: Optional[int] = None, init: Optional[str] = None,
            max_iter: int = 50, mask: Any = None, bias: Any = "auto", lambda_noise: Optional[float] = None,
            bias_degree: Optional[int] = None, bias_degree_strong: Optional[int] = None, interior_centroids: Any = True,
            bias_iterations: Optional[int] = None, spacing: Optional[Sequence[float]] = None, affine: Any = None,
            device: Optional[str] = None, progress: Progress = None) -> Tuple[Volume, Report]:
    """Segment a 3D image into L classes (HEWCVT-3D, EWCVT-3D or k-means), as `hewmesh segment`.

    image               a nibabel image, a hewmesh.Volume, a path, or a 3-D array indexed [i, j, k] (any
                        of uint8..int32, float32, float64; C, Fortran or strided) with spacing or affine
    classes             number of clusters L, in [2, 255] (--classes, default 4)
    method              hewcvt | ewcvt | kmeans (--method)
    lambda_             edge-term weight (intensities in [0,1], n̂ a fraction); default 0.015 for hewcvt
                        (with bias off: max(0.015, 8 x noise sigma^2)), 0.01 for ewcvt (--lambda)
    omega               ω-ring radius in voxels, [1, 10] (--omega)
    seed                random initialisation from this seed (default: deterministic histogram init)
    random_candidates   random init with bias on or HEWCVT's interior centroids: converge this many seeded
                        random starts by 1D k-means, keep the lowest-energy one (default 16)
    init                histogram | quantile | random (default histogram; random when seed is given)
    max_iter            maximum iterations (--max-iter, default 50)
    mask                only voxels where this label image is non-zero are clustered (labels 1..L;
                        outside 0); a volume like image, of the same dimensions
    bias                joint bias-field correction: "auto" (default: its degree, none included, chosen by the
                        data) | True/"on" (forced) | False/"off" (the paper)
    lambda_noise        when lambda_ is not given: lambda = this x (estimated noise sigma)^2; 0 = fixed
                        lambda (also with bias off)
    bias_degree         total degree of the log bias-field polynomial, [1, 7]
    bias_degree_strong  degree once the fitted log field spreads more than 0.05 (strong non-uniformity);
                        <= bias_degree: never (default 5)
    interior_centroids  HEWCVT: centroids from voxels whose ring neighbours share their label (partial
                        volume left out): True/"on" (default) | False/"off" (the paper's update)
    bias_iterations     refit the bias field during the first N iterations
    spacing, affine     the geometry of a bare array: voxel size in mm, or the 4x4 voxel-to-world affine
    device              auto | gpu | cpu (--device; default $HEWMESH_DEVICE, else auto)
    progress            callable(stage, fraction, detail), called after iterations

    Returns (labels, report): a Volume of uint16 labels on the image's grid (0 the darkest class; with a
    mask 0 outside and 1..L inside) and the --report dict. Raises InputError for bad input or options,
    DeviceError (device gpu without a device), KeyboardInterrupt on Ctrl-C (after the current iteration).
    """
    t = volume_tuple(image, spacing, affine, "image")
    m = None if mask is None else labels_tuple(mask, None, t[1] if _is_bare(mask) else None, "mask")
    labels, report = _hewmesh.segment(t, m, classes, method, lambda_, omega, seed, random_candidates, init or "", max_iter,
                                      bias_mode(bias), lambda_noise, bias_degree, bias_degree_strong,
                                      on_off("interior-centroids", interior_centroids), bias_iterations, _device(device),
                                      progress)
    return _wrap_volume(labels), report


def _memory_size(value: Any) -> int:
    """Bytes from an int or a string such as "6G", "512M" (K, M, G, T: powers of 1024), as --memory-limit."""
    if value is None:
        return 0
    if isinstance(value, int) and not isinstance(value, bool):
        if value <= 0:
            raise input_error("memory_limit must be positive, got %d" % value)
        return value
    text = str(value).strip().upper().removesuffix("IB").removesuffix("B")
    units = {"K": 1, "M": 2, "G": 3, "T": 4}
    scale = 1024 ** units[text[-1]] if text and text[-1] in units else 1
    number = text[:-1] if scale > 1 else text
    try:
        v = float(number)
    except ValueError:
        raise input_error("memory_limit %r: expected bytes or a size such as 6G, 512M" % (value,)) from None
    if not v > 0:
        raise input_error("memory_limit %r: expected a positive size" % (value,))
    return int(v * scale)


def segment_store(input: Any, output: Any, *, classes: int = 4, method: str = "hewcvt", lambda_: Optional[float] = None,
                  omega: int = 1, max_iter: int = 50, bias: Any = "auto", memory_limit: Any = None, stream: bool = False,
                  sweeps: int = 8, progress: Progress = None) -> Report:
    """Segment an OME-Zarr image into an OME-Zarr label store, as `hewmesh segment IN.zarr -o OUT.zarr`:
    in memory when it fits, else block by block (`--memory-limit`; docs/cli.md, "Volumes past memory").

    input, output   paths of .zarr stores (the output's labels under labels/segmentation, with a pyramid)
    classes, method, lambda_, omega, max_iter, bias   as for hewmesh.segment
    memory_limit    bytes (int) or a size such as "6G" (--memory-limit; default: the machine's available memory)
    stream          stream whatever the size (--stream)
    sweeps          streamed: Jacobi sweeps per block with the frozen globals (--stream-sweeps, 0..100)
    progress        callable(stage, fraction, detail)

    Returns the --report dict: a segment report, or for a streamed run its "streamed" and "sample" sections.
    The labels are on disk only: a volume past memory does not fit in a numpy array either. Raises
    InputError for bad input or options, KeyboardInterrupt on Ctrl-C (nothing written then).
    """
    return _hewmesh.segment_store(os.fspath(input), os.fspath(output), classes, method, lambda_, omega, max_iter,
                                  bias_mode(bias), _memory_size(memory_limit), bool(stream), sweeps, progress)


def _is_bare(obj: Any) -> bool:
    """An array without geometry of its own (a mask then takes the image's)."""
    return not isinstance(obj, (Volume, str, os.PathLike)) and not (hasattr(obj, "affine") and hasattr(obj, "dataobj"))


def mesh_tet(labels: Any, *, step: int = 1, adaptive: bool = False, max_level: int = 5, mass_centre: float = 0.0,
             mesh_background: bool = False, flow: str = "none", steps: Optional[int] = None, dt: float = 0.02,
             improve: Any = False, size: Optional[str] = None, spacing: Optional[Sequence[float]] = None,
             affine: Any = None, device: Optional[str] = None, progress: Progress = None) -> Tuple[Mesh, Report]:
    """Multi-material tetrahedral mesh of a label volume by dual contouring, as `hewmesh mesh`.

    labels           label volume (integers 0..65535; 0 is background): a Volume, a nibabel image, a
                     path, or an integer array with spacing or affine
    step             mesh the labels on a grid this many voxels coarser (majority vote keeping each
                     label's volume); volumes are reported against the input's voxels; 1 = full
                     resolution (--step, 1..16)
    adaptive         mesh on a 2:1 balanced octree of voxels: one voxel at material interfaces (the same
                     interfaces and volumes as the uniform mesh), up to 2^max_level voxels a side inside;
                     needs mass_centre 0
    max_level        with adaptive: coarsest cell 2^B voxels a side (0: a voxel mesh), 0..12
    mass_centre      move boundary cells' dual vertices this far (0..1) towards the mass centre of their
                     material change edges' midpoints (0 keeps voxel-exact volumes)
    mesh_background  also mesh label 0
    flow             interface smoothing after meshing: gho (anisotropic), gho-iso (chi = 1), laplace
                     (umbrella, shrinks) or none (--flow)
    steps            flow steps (default 100 for gho, 150 for gho-iso)
    dt               step in units of the mean edge length^5 (default 0.02)
    improve          quality improvement after the smoothing (as hewmesh.improve): True/"on" | False/"off"
    size             with adaptive: per-tissue leaf sizes in mm, "LABEL=MM,...,default=MM" (label numbers;
                     --size); report["adaptive"]["sizes"] lists the sizes asked and got
    spacing, affine  the geometry of a bare array: voxel size in mm, or the 4x4 voxel-to-world affine
    device           auto | gpu | cpu, for the flow
    progress         callable(stage, fraction, detail)

    Returns (mesh, report): the checked tet mesh and the --report dict (quality, per-material elements,
    volumes and voxel volumes, smooth/raw/improve sections, counts, check).
    """
    labels_t = labels_tuple(labels, spacing, affine)
    mesh, report = _hewmesh.mesh_tet(labels_t, step, bool(adaptive), max_level, mass_centre, bool(mesh_background), flow, steps,
                                     dt, on_off("improve", improve), size or "", _device(device), progress)
    return _wrap_mesh(mesh), report


def mesh_hex(labels: Any, *, step: int = 1, pillow: Any = True, repair: Any = True, hex_mass_centre: float = 0.25,
             mesh_background: bool = False, adaptive: bool = False, adaptive_scheme: str = "octree",
             max_level: Optional[int] = None, flow: str = "none", steps: Optional[int] = None, dt: float = 0.02,
             spacing: Optional[Sequence[float]] = None, affine: Any = None, device: Optional[str] = None,
             progress: Progress = None) -> Tuple[Mesh, Report]:
    """Pillowed, optimised hexahedral mesh of a label volume, as `hewmesh mesh --type hex`.

    labels           label volume (integers 0..65535; 0 is background), as for mesh_tet
    step             mesh the labels on a grid this many voxels coarser (1..16)
    pillow           insert a pillow layer along every material boundary (no doublets): True | False
    repair           relabel voxels whose material boundary is not a manifold (False: such labels are an
                     error naming the voxel)
    hex_mass_centre  move boundary vertices this far (0..1) towards the mass centres as quality allows
    mesh_background  also mesh label 0
    adaptive         voxel cubes at interfaces, coarser cubes inside, by adaptive_scheme
    adaptive_scheme  octree (2:1 refinement by paired sheets, up to 2^max_level voxels, default 3) or
                     sheets (3-refinement by pillowed sheets, up to 3^max_level voxels, default 2)
    max_level        with adaptive: coarsest cube 2^B (octree, B <= 5) or 3^B (sheets, B <= 4) voxels
    flow             GHO smoothing of the interfaces: while meshing (uniform) or of the finished mesh
                     (adaptive): gho | gho-iso | laplace | none
    steps, dt        flow steps (default 100, 150 for gho-iso) and step size (default 0.02)
    spacing, affine  the geometry of a bare array: voxel size in mm, or the 4x4 voxel-to-world affine
    device           auto | gpu | cpu, for the flow
    progress         callable(stage, fraction, detail)

    Returns (mesh, report): the checked hex mesh and the --report dict.
    """
    labels_t = labels_tuple(labels, spacing, affine)
    mesh, report = _hewmesh.mesh_hex(labels_t, step, on_off("pillow", pillow), on_off("repair", repair), hex_mass_centre,
                                     bool(mesh_background), bool(adaptive), adaptive_scheme, max_level, flow, steps, dt,
                                     _device(device), progress)
    return _wrap_mesh(mesh), report


def smooth(mesh: Any, *, flow: str = "gho", steps: Optional[int] = None, dt: float = 0.02, device: Optional[str] = None,
           progress: Progress = None) -> Tuple[Mesh, Report]:
    """Smooth a tet or hex mesh's material interfaces by the GHO flow (volume and feature preserving), the
    interior following so that no element inverts, as `hewmesh smooth`.

    mesh      a hewmesh.Mesh, a meshio.Mesh or a mesh file; it is not changed
    flow      gho (anisotropic), gho-iso (chi = 1), laplace (umbrella, shrinks) or none
    steps     flow steps (default 100 for gho, 150 for gho-iso)
    dt        step in units of the mean edge length^5 (default 0.02)
    device    auto | gpu | cpu (default $HEWMESH_DEVICE, else auto)
    progress  callable(stage, fraction, detail)

    Returns (mesh, report): the smoothed mesh (same kind) and the --report dict (per-material volumes,
    displacements, steps, seconds, kernel_seconds, inverted).
    """
    out, report = _hewmesh.smooth(mesh_tuple(mesh), flow, steps, dt, _device(device), progress)
    return _wrap_mesh(out), report


def improve(mesh: Any, *, target_min_dihedral: float = 0.0, max_passes: int = 8, volume_budget: float = 0.005,
            restore_volumes: bool = True, surface_offsets: bool = True, parts: int = 2, threads: int = 0,
            part_passes: int = 4, cleanup_targets: Sequence[float] = (0.31, 21.0, 148.0), cleanup_rounds: int = 3,
            progress: Progress = None) -> Tuple[Mesh, Report]:
    """Improve tet quality (smoothing, face swaps, edge removal, edge splits, boundary cap removal) keeping
    the material interfaces, as `hewmesh improve`.

    mesh                 a tet hewmesh.Mesh, meshio.Mesh or file; checked first (inverted tets refused)
    target_min_dihedral  stop once the minimum dihedral angle reaches D degrees (0: run all passes), 0..70
    max_passes           passes of swaps + smoothing at most, 1..1000
    volume_budget        per-material volume drift the surface moves and cap removals may accumulate
                         (relative), 0..0.05
    restore_volumes      after every pass give each material its input volume back by tiny normal offsets
                         of its surface vertices
    surface_offsets      move the surface and curve vertices of the tets still bad after the other
                         operations along the interface normal, within the interface deviation gate
    parts                improve a mesh of at least 500 k tets as this many slabs at once, then the bands
                         round their cuts (1: the whole mesh at once); the result depends on this, not on
                         threads, 1..64
    threads              threads for the parts (0: one per hardware thread), 0..256
    part_passes          passes at most in the slabs of parts (0: max_passes), 0..1000
    cleanup_targets      (JL, MIN, MAX): the cleanup improves again the regions round the tets with Joe-Liu
                         below JL or a dihedral angle outside [MIN, MAX] degrees
    cleanup_rounds       cleanup rounds at most (0: none), 0..100
    progress             callable(stage, fraction, detail)

    Returns (mesh, report): the improved, checked mesh and the --report dict (before/after quality and
    histograms, operations per pass, interface Hausdorff, seconds).
    """
    ct = tuple(float(x) for x in cleanup_targets)
    if len(ct) != 3:
        raise input_error("--cleanup-targets: expected JL,MIN,MAX")
    out, report = _hewmesh.improve(mesh_tuple(mesh), float(target_min_dihedral), max_passes, float(volume_budget),
                                   bool(restore_volumes), bool(surface_offsets), parts, threads, part_passes, ct,
                                   cleanup_rounds, progress)
    return _wrap_mesh(out), report


def check(mesh: Any, *, intersections: bool = True, strict: bool = False) -> Report:
    """The invariant checker, as `hewmesh check --json`: positive cells, conforming faces, closed manifold
    material surfaces and (tets, unless intersections is False) no two surface faces intersecting.

    Returns the report dict ("ok" and the counts); with strict, a broken mesh raises InputError with the
    message `hewmesh check` prints.
    """
    return _hewmesh.check(mesh_tuple(mesh), bool(intersections), bool(strict))


def quality(mesh: Any) -> Report:
    """Mesh quality, as `hewmesh quality --json`: tets' dihedral angles and Joe-Liu, hexes' scaled Jacobian
    and condition number, volumes per material, histograms."""
    return _hewmesh.quality(mesh_tuple(mesh))


class RunResult:
    """What run() made: report (report.json's content) and the files in output_dir, read on demand."""

    __slots__ = ("report", "output_dir", "_cache")

    def __init__(self, report: Report, output_dir: Path):
        self.report = report
        self.output_dir = output_dir
        self._cache: Dict[str, Any] = {}

    @property
    def outputs(self) -> list:
        return list(self.report.get("outputs", []))

    def _read(self, name: str, reader: Callable[[Path], Any]) -> Any:
        if name not in self._cache:
            self._cache[name] = reader(self.output_dir / name)
        return self._cache[name]

    @property
    def labels(self) -> Volume:
        """labels.nii.gz."""
        return self._read("labels.nii.gz", load_labels)

    @property
    def tet(self) -> Mesh:
        """tet.vtu, the final tet mesh."""
        return self._read("tet.vtu", Mesh.read)

    @property
    def hex(self) -> Mesh:
        """hex.vtu."""
        return self._read("hex.vtu", Mesh.read)

    def __repr__(self) -> str:
        return f"RunResult({str(self.output_dir)!r}, outputs={self.outputs})"


def run(image: Any = None, output_dir: "os.PathLike[str] | str" = "hewmesh-out", *, classes: int = 4, method: str = "hewcvt",
        lambda_: Optional[float] = None, bias: Any = "auto", seed: int = 1, max_iter: int = 50, from_: str = "segment",
        mesh: str = "tet,hex", formats: Any = "", mesh_step: int = 0, adaptive: bool = False, flow: str = "gho",
        steps: int = 100, improve: Any = True, pillow: Any = True, dims: Any = None, type: Optional[str] = None,
        spacing: Any = None, affine: Any = None, volume: Optional[int] = None, device: Optional[str] = None,
        progress: Progress = None) -> RunResult:
    """The whole pipeline, as `hewmesh run`: segment -> tet mesh -> GHO smoothing -> improvement, a
    GHO-smoothed hex mesh beside them, pictures and report.json/report.html, all in output_dir.

    image       input volume: a path (any format hewmesh reads; default the Colin27 ch2bet of Debian's
                mricron-data), or a nibabel image, hewmesh.Volume or array (with spacing or affine)
                taken from memory
    output_dir  output folder (-o, default hewmesh-out)
    classes     number of tissue classes L, background included (--classes, default 4)
    method      segmentation: hewcvt | ewcvt | kmeans
    lambda_     edge-weight λ (default: per method)
    bias        joint bias-field correction: "auto" (default) | True/"on" | False/"off"
    seed        random seed (default 1)
    max_iter    segmentation iterations at most (default 50)
    from_       resume: segment | mesh (reuses output_dir/labels.nii.gz) | smooth (reuses tet_raw.vtu)
    mesh        meshes to make: tet, hex or tet,hex
    formats     mesh formats besides .vtu: "msh,mesh,inp" or a list of them
    mesh_step   mesh the labels on a grid this many voxels coarser (majority vote); 1 = full resolution;
                0 (default) = auto, as the CLI's --mesh-step auto: 3
    adaptive    adaptive meshes, the same interfaces as the uniform ones: tets on a 2:1 balanced voxel
                octree, hexes by the 2:1 octree of pillowed sheets
    flow        interface smoothing: gho | gho-iso | laplace | none
    steps       smoothing steps (default 100)
    improve     tet quality improvement: True/"on" | False/"off"
    pillow      hex pillowing: True/"on" | False/"off"
    dims, type, spacing, volume   a headerless raw input file's voxels per axis, voxel type and voxel
                size (mm), a 4-D file's volume (as --dims, --type, --spacing, --volume)
    affine      with an array: its 4x4 voxel-to-world affine (mm; or spacing for an axis-aligned grid)
    device      auto | gpu | cpu (default $HEWMESH_DEVICE, else auto)
    progress    callable(stage, fraction, detail): (stage, 0, "started"), updates, (stage, 1, summary)

    Returns a RunResult: .report (report.json), .output_dir, .outputs, and .labels, .tet, .hex read back.
    The pictures are the CPU slice overlays (labels_{axial,coronal,sagittal}.png); the CLI's mesh
    renders need its viewer. Raises as the stages do; a KeyboardInterrupt keeps the finished stages' files.
    """
    fmts = formats if isinstance(formats, str) else ",".join(formats)
    if image is None or isinstance(image, (str, os.PathLike)):
        if affine is not None:
            raise input_error("affine: only with an image in memory")
        path = None if image is None else os.fspath(image)
        report = _hewmesh.run(path, None, os.fspath(output_dir), classes, method, lambda_, bias_mode(bias), seed,
                              max_iter, from_, mesh, fmts, mesh_step, bool(adaptive), flow, steps, on_off("improve", improve),
                              on_off("pillow", pillow), _csv(dims), type, _csv(spacing), volume, _device(device), progress)
    else:
        if dims is not None or type is not None or volume is not None:
            raise input_error("dims, type and volume: only for a headerless raw input file")
        t = volume_tuple(image, spacing, affine, "image")
        report = _hewmesh.run(None, t, os.fspath(output_dir), classes, method, lambda_, bias_mode(bias), seed, max_iter,
                              from_, mesh, fmts, mesh_step, bool(adaptive), flow, steps, on_off("improve", improve),
                              on_off("pillow", pillow), None, None, None, None, _device(device), progress)
    return RunResult(report, Path(output_dir))


def _csv(v: Any) -> Optional[str]:
    if v is None or isinstance(v, str):
        return v
    return ",".join(str(x) for x in v)
