"""spherize: one-to-one maps of closed, connected, manifold, genus-0 triangle
meshes onto the unit sphere (Python binding of the C library, with ctypes).

    import numpy as np, spherize
    sphere, report = spherize.map(vertices, triangles)   # (n, 3) float64, Report
    d = spherize.measure(vertices, triangles, sphere)   # Distortion

``vertices`` is an (n, 3) array of floats: any float64 view whose rows are at
least 24 bytes apart with contiguous x, y, z (an interleaved vertex buffer,
``buf[:, :3]``) is passed to the library without a copy; anything else is
copied to a packed float64 array.  ``triangles`` is an (m, 3) array of
integers, 0-based, wound consistently (outward or inward; the map keeps the
input's orientation).

Every failure raises a `SpherizeError` subclass carrying the library's
`Status` and message: `InvalidMeshError` (the mesh is not closed genus 0,
...), `InvalidOptionError`, `Cancelled`, `MapFailedError`,
`SpherizeMemoryError`, `InternalError`.  The shared library is found through
``$SPHERIZE_LIBRARY``, this package's folder, the system, then a developer's
``target/release`` (see `spherize._native`).
"""

from __future__ import annotations

import ctypes
import operator
from ctypes import byref, c_int32, c_size_t, sizeof
from dataclasses import dataclass, fields
from typing import Callable, NamedTuple, Optional, Union

import numpy as np

from . import _native
from ._native import library_path
from .constants import HEADER_VERSION, Curvature, Energy, Flag, Method, Path, Stage
from .errors import (
    Cancelled,
    InternalError,
    InvalidMeshError,
    InvalidOptionError,
    LibraryNotFoundError,
    MapFailedError,
    SpherizeError,
    SpherizeMemoryError,
    Status,
    error_class_for,
)

__version__ = "0.1.0"

# trimesh and pymeshlab are imported only when these are called.
from ._trimesh import map_trimesh  # noqa: E402
from .meshlab import map_current_mesh as map_meshset  # noqa: E402

# `map` is left out of __all__ so that `from spherize import *` does not shadow the
# builtin; call it as spherize.map.
__all__ = [
    "map_trimesh",
    "map_meshset",
    "measure",
    "validate",
    "simplify",
    "version",
    "version_info",
    "status_name",
    "library_path",
    "Report",
    "Distortion",
    "Validation",
    "SimplifiedMesh",
    "Status",
    "Stage",
    "Path",
    "Method",
    "Curvature",
    "Energy",
    "Flag",
    "HEADER_VERSION",
    "SpherizeError",
    "InvalidMeshError",
    "InvalidOptionError",
    "Cancelled",
    "MapFailedError",
    "SpherizeMemoryError",
    "InternalError",
    "LibraryNotFoundError",
]

#: A progress callback: (fraction of the current stage in [0, 1], stage) -> cancel?
ProgressCallback = Callable[[float, Union[Stage, int]], object]

_U32_MAX = 0xFFFFFFFF


# ---------------------------------------------------------------------------
# Results.


@dataclass(frozen=True)
class Report:
    """What a run of `map` measured (``struct spherize_report``, same fields)."""

    input_vertices: int
    input_faces: int
    unreferenced_vertices: int
    simplified_vertices: int
    simplified_faces: int
    collapses: int
    fallback_collapses: int
    base_vertices: int
    flatten_moves: int
    flatten_rounds: int
    invisible_faces_after_flatten: int
    splits: int
    relax_moves: int
    path: Union[Path, int]
    hausdorff: float
    hausdorff_input_to_simplified: float
    hausdorff_simplified_to_input: float
    angle_distortion_sum: float
    angle_distortion_mean: float
    area_distortion: float
    flipped_faces: int
    degenerate_faces: int
    time_validate: float
    time_normalize: float
    time_simplify: float
    time_flatten: float
    time_project: float
    time_reinsert: float
    time_relax: float
    time_certify: float
    time_total: float
    stretch_efficiency: float
    area_ratio_std: float
    log_area_std: float
    area_weight: float
    optimize_levels: int
    optimize_iterations: int
    rebalance_iterations: int


@dataclass(frozen=True)
class Distortion:
    """Distortion of a map (``struct spherize_distortion``, same fields; see the header
    for each formula)."""

    angle_sum: float
    angle_mean: float
    area: float
    flipped: int
    degenerate: int
    covering_degree: int
    log_area_mean: float
    log_area_std: float
    angle_error_mean_deg: float
    conformal_mean: float
    conformal_max: float
    stretch_efficiency: float
    area_ratio_std: float


@dataclass(frozen=True)
class Validation:
    """Result of `validate`: +1 when the faces wind outward, -1 inward; and the
    number of vertices used by no face (0 unless ``ignore_unreferenced``)."""

    orientation: int
    unreferenced_vertices: int


class SimplifiedMesh(NamedTuple):
    """Result of `simplify`: the step-2 mesh in the input's coordinates and winding."""

    positions: np.ndarray  # (k, 3) float64
    vertex_ids: np.ndarray  # (k,) uint32: index of each vertex in the input
    triangles: np.ndarray  # (t, 3) uint32, indexing `positions`


def _from_struct(cls, s):
    values = {f.name: getattr(s, f.name) for f in fields(cls)}
    if "path" in values:
        try:
            values["path"] = Path(values["path"])
        except ValueError:
            pass
    return cls(**values)


# ---------------------------------------------------------------------------
# Input conversion.


class _Points:
    """An (n, 3) float64 array as (pointer, stride in bytes, count), kept alive."""

    def __init__(self, values, name: str):
        a = np.asarray(values)
        if a.ndim != 2 or a.shape[1] != 3:
            raise ValueError(f"{name} must have shape (n, 3), not {a.shape}")
        if a.dtype.kind not in "fiu":
            raise TypeError(f"{name} must hold real numbers, not {a.dtype}")
        if not (
            a.dtype == np.float64
            and a.dtype.isnative
            and a.strides[1] == 8
            and a.strides[0] >= 24
            and a.shape[0] > 0
        ):
            a = np.ascontiguousarray(a, dtype=np.float64)
        self.count = a.shape[0]
        if self.count == 0:
            a = np.zeros((1, 3))  # a valid pointer; the count stays 0
        self.array = a
        self.stride = a.strides[0] if self.count > 1 else 24
        self.ptr = a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


class _Triangles:
    """An (m, 3) integer array as packed uint32 (pointer, count), kept alive."""

    def __init__(self, values, vertex_count: int):
        t = np.asarray(values)
        if t.ndim != 2 or t.shape[1] != 3:
            raise ValueError(f"triangles must have shape (m, 3), not {t.shape}")
        if t.dtype.kind not in "iu":
            raise TypeError(f"triangles must hold integers, not {t.dtype}")
        if t.size:
            bad = (t < 0) | (t > _U32_MAX) if t.dtype.kind == "i" else (t > _U32_MAX)
            if bad.any():
                f, c = np.argwhere(bad)[0]
                raise InvalidMeshError(
                    Status.INDEX_OUT_OF_RANGE,
                    f"face {f} uses vertex {t[f, c]} but there are {vertex_count} vertices",
                )
        self.count = t.shape[0]
        t = np.ascontiguousarray(t, dtype=np.uint32)
        if self.count == 0:
            t = np.zeros((1, 3), dtype=np.uint32)
        self.array = t
        self.ptr = t.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32))


def _u32(name: str, value, minimum: int) -> int:
    try:
        v = operator.index(value)
    except TypeError:
        raise InvalidOptionError(
            Status.INVALID_OPTION, f"{name} is {value!r} but must be an integer"
        ) from None
    if not minimum <= v <= _U32_MAX:
        raise InvalidOptionError(
            Status.INVALID_OPTION,
            f"{name} is {v} but must be in [{minimum}, {_U32_MAX}] (None for the default)",
        )
    return v


def _enum_option(name: str, value, enum_cls) -> int:
    if isinstance(value, str):
        try:
            return int(enum_cls[value.upper()])
        except KeyError:
            names = ", ".join(repr(m.name.lower()) for m in enum_cls)
            raise InvalidOptionError(
                Status.INVALID_OPTION, f"{name} is {value!r} but must be one of {names}"
            ) from None
    # Integers go to the library unchanged: it names an unknown value itself.
    return _u32(name, value, 0)


def _area_weight(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidOptionError(
            Status.INVALID_OPTION,
            f"area_weight is {value!r} but must be a number in (0, 1] (None for the energy's own)",
        )
    w = float(value)
    if w == 0:
        raise InvalidOptionError(
            Status.INVALID_OPTION,
            "area_weight = 0 cannot be passed to the library (0 means the energy's own weight "
            "in the C API); for angles only use energy='conformal'",
        )
    return w  # the library checks the range (and refuses NaN)


class _Progress:
    """Wraps a Python callback for C. An exception inside it cancels the call;
    it is re-raised after the call returns."""

    def __init__(self, callback: Optional[ProgressCallback]):
        self.callback = callback
        self.exception: Optional[BaseException] = None
        self.cfunc = _native.PROGRESS_FN(self._call) if callback is not None else None

    def _call(self, fraction, stage, _user_data):
        if self.exception is not None:
            return 1
        try:
            try:
                s = Stage(stage)
            except ValueError:
                s = stage
            return 1 if self.callback(fraction, s) else 0
        except BaseException as e:  # noqa: BLE001 - must never unwind into C
            self.exception = e
            return 1


def _options(
    *,
    method=None,
    curvature=None,
    err=None,
    dist=None,
    iterations=None,
    max_rounds=None,
    relax_sweeps=None,
    alexa_iterations=None,
    energy=None,
    area_weight=None,
    threads=None,
    newton=False,
    ignore_unreferenced=False,
    progress: Optional[_Progress] = None,
) -> _native.spherize_options:
    lib = _native.library()
    o = _native.spherize_options()
    _check(lib.spherize_options_init(byref(o), sizeof(o)))
    flags = 0
    if method is not None:
        o.method = _enum_option("method", method, Method)
    if curvature is not None:
        o.curvature = _enum_option("curvature", curvature, Curvature)
    if err is not None:
        if err == 0:
            flags |= Flag.NO_SIMPLIFY
        else:
            o.err = float(err)  # the library checks the range
    if dist is not None:
        if dist == 0:
            raise InvalidOptionError(
                Status.INVALID_OPTION,
                "dist = 0 cannot be passed to the library (0 means the default 1e-4 in the "
                "C API); use a small positive value",
            )
        o.dist = float(dist)
    if iterations is not None:
        o.iterations = _u32("iterations", iterations, 1)
    if max_rounds is not None:
        o.max_rounds = _u32("max_rounds", max_rounds, 1)
    if relax_sweeps is not None:
        if _u32("relax_sweeps", relax_sweeps, 0) == 0:
            flags |= Flag.NO_RELAX
        else:
            o.relax_sweeps = relax_sweeps
    if alexa_iterations is not None:
        o.alexa_iterations = _u32("alexa_iterations", alexa_iterations, 1)
    if energy is not None:
        o.energy = _enum_option("energy", energy, Energy)
    if area_weight is not None:
        o.area_weight = _area_weight(area_weight)
    if threads is not None:
        o.threads = _u32("threads", threads, 0)  # the library checks the bound (1024)
    if newton:
        flags |= Flag.NEWTON
    if ignore_unreferenced:
        flags |= Flag.IGNORE_UNREFERENCED
    o.flags = int(flags)
    if progress is not None and progress.cfunc is not None:
        o.progress = progress.cfunc
    return o


def _check(status: int, progress: Optional[_Progress] = None) -> None:
    """Raises the exception of a failed call (the callback's own exception first)."""
    if progress is not None and progress.exception is not None:
        e = progress.exception
        progress.exception = None
        raise e
    if status != Status.OK:
        raise error_class_for(status)(status, _native.last_error_message())


# ---------------------------------------------------------------------------
# The API.


def map(
    vertices,
    triangles,
    method: Union[str, int, Method] = "curvature",
    *,
    err: Optional[float] = None,
    iterations: Optional[int] = None,
    dist: Optional[float] = None,
    curvature: Union[str, int, Curvature, None] = None,
    max_rounds: Optional[int] = None,
    relax_sweeps: Optional[int] = None,
    alexa_iterations: Optional[int] = None,
    energy: Union[str, int, Energy] = "balanced",
    area_weight: Optional[float] = None,
    threads: int = 0,
    newton: bool = False,
    ignore_unreferenced: bool = False,
    progress: Optional[ProgressCallback] = None,
) -> tuple[np.ndarray, Report]:
    """Maps the mesh one-to-one onto the unit sphere (``spherize_map``).

    Returns ``(sphere, report)``: an (n, 3) float64 array of unit vectors, one per
    vertex, on which every face keeps the input's orientation seen from the
    origin and the faces cover the sphere once; and a `Report`.

    - ``method``: ``"curvature"`` (the paper's method, always bijective),
      ``"alexa"`` or ``"radial"`` (baselines), or a `Method`.
    - ``err``: step 2's Hausdorff bound, a fraction of the bounding-box diagonal
      in [0, 1]; 0 means no simplification; None the default 0.05.
    - ``iterations``: flattening iterations per round (default 1000);
      ``dist``: the flattening threshold (> 0, default 1e-4);
      ``curvature``: ``"ks"`` (default) or ``"k"``; ``max_rounds`` (default 20);
      ``relax_sweeps`` (sweeps of the optimizer's final phase on the full mesh,
      each one iteration, six and two steep ones with ``energy="authalic"``;
      0: none; default 4);
      ``alexa_iterations``.
    - ``energy``: what the optimizer of the sphere embedding minimizes:
      ``"balanced"`` (default; area and angles, area weight 0.77; where the map
      it leaves has a log-area std above 0.5, shrunk limbs, it goes on at the
      area weight 0.9, and if still crushed (above 2) maps again with the levels spread,
      ``report.rebalance_iterations``), ``"conformal"``
      (angles only, 0) or ``"authalic"`` (area, 0.99), or an `Energy`.
      ``area_weight``: overrides the energy's weight of area against angles, in
      (0, 1]; None for the energy's own (for angles only use ``"conformal"``). The
      weight used is ``report.area_weight``; a weight of the caller's is kept
      throughout (no rebalancing).
    - ``threads``: threads of the optimizer (step 5 and after), at most 1024;
      0 (the default): one per core. The map is the same, bit for bit, for any
      number.
    - ``newton``: the final phase takes projected Newton steps
      (``SPHERIZE_FLAG_NEWTON``): lower distortion for the same ``relax_sweeps``,
      each iteration several times slower. Always on with ``energy="conformal"``
      and ``energy="authalic"``.
    - ``ignore_unreferenced``: accept vertices used by no face (mapped radially).
    - ``progress(fraction, stage) -> bool``: called during the run; a true
      result cancels it (`Cancelled`). An exception inside the callback
      cancels the run and is re-raised here.
    """
    lib = _native.library()
    p = _Points(vertices, "vertices")
    t = _Triangles(triangles, p.count)
    prog = _Progress(progress)
    o = _options(
        method=method,
        curvature=curvature,
        err=err,
        dist=dist,
        iterations=iterations,
        max_rounds=max_rounds,
        relax_sweeps=relax_sweeps,
        alexa_iterations=alexa_iterations,
        energy=energy,
        area_weight=area_weight,
        threads=threads,
        newton=newton,
        ignore_unreferenced=ignore_unreferenced,
        progress=prog,
    )
    out = np.empty((max(p.count, 1), 3), dtype=np.float64)
    report = _native.spherize_report()
    report.struct_size = sizeof(report)
    status = lib.spherize_map(
        p.ptr,
        p.stride,
        p.count,
        t.ptr,
        t.count,
        byref(o),
        out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
        byref(report),
    )
    _check(status, prog)
    return out[: p.count], _from_struct(Report, report)


def validate(vertices, triangles, *, ignore_unreferenced: bool = False) -> Validation:
    """Checks the mesh as `map` would, without mapping it (``spherize_validate``).
    Raises `InvalidMeshError` with the same status and message as `map`."""
    lib = _native.library()
    p = _Points(vertices, "vertices")
    t = _Triangles(triangles, p.count)
    o = _options(ignore_unreferenced=ignore_unreferenced)
    orientation, unreferenced = c_int32(), c_size_t()
    _check(
        lib.spherize_validate(
            p.ptr, p.stride, p.count, t.ptr, t.count, byref(o), byref(orientation), byref(unreferenced)
        )
    )
    return Validation(orientation.value, unreferenced.value)


def measure(vertices, triangles, sphere) -> Distortion:
    """Distortion of a map of the mesh onto the sphere (``spherize_measure``).
    ``sphere`` is an (n, 3) array (from `map` or any other tool); flipped and
    degenerate faces are counted, not refused."""
    lib = _native.library()
    p = _Points(vertices, "vertices")
    t = _Triangles(triangles, p.count)
    s = _Points(sphere, "sphere")
    if s.count != p.count:
        raise ValueError(f"sphere has {s.count} points but vertices has {p.count}")
    d = _native.spherize_distortion()
    d.struct_size = sizeof(d)
    _check(lib.spherize_measure(p.ptr, p.stride, p.count, t.ptr, t.count, s.ptr, s.stride, byref(d)))
    return _from_struct(Distortion, d)


def simplify(
    vertices,
    triangles,
    *,
    err: Optional[float] = None,
    ignore_unreferenced: bool = False,
    progress: Optional[ProgressCallback] = None,
) -> SimplifiedMesh:
    """Step 2 alone (``spherize_simplify``): the quadric simplification `map` would
    run with this ``err``, returned in the input's coordinates and winding."""
    lib = _native.library()
    p = _Points(vertices, "vertices")
    t = _Triangles(triangles, p.count)
    prog = _Progress(progress)
    o = _options(err=err, ignore_unreferenced=ignore_unreferenced, progress=prog)
    nv, nt = c_size_t(), c_size_t()
    args = (p.ptr, p.stride, p.count, t.ptr, t.count, byref(o))
    _check(lib.spherize_simplify(*args, 0, 0, byref(nv), byref(nt), None, None, None), prog)
    positions = np.empty((max(nv.value, 1), 3), dtype=np.float64)
    ids = np.empty(max(nv.value, 1), dtype=np.uint32)
    tris = np.empty((max(nt.value, 1), 3), dtype=np.uint32)
    u32p = ctypes.POINTER(ctypes.c_uint32)
    status = lib.spherize_simplify(
        *args,
        nv.value,
        nt.value,
        byref(nv),
        byref(nt),
        positions.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
        ids.ctypes.data_as(u32p),
        tris.ctypes.data_as(u32p),
    )
    _check(status, prog)
    return SimplifiedMesh(positions[: nv.value], ids[: nv.value], tris[: nt.value])


def version() -> str:
    """Version of the loaded library, "MAJOR.MINOR.PATCH" (``spherize_version``)."""
    return _native.library().spherize_version(None, None, None).decode()


def version_info() -> tuple[int, int, int]:
    """(major, minor, patch) of the loaded library."""
    m, n, p = ctypes.c_uint32(), ctypes.c_uint32(), ctypes.c_uint32()
    _native.library().spherize_version(byref(m), byref(n), byref(p))
    return (m.value, n.value, p.value)


def status_name(status: int) -> str:
    """The header's name of a status ("SPHERIZE_GENUS_NOT_ZERO"), from the library."""
    return _native.library().spherize_status_name(int(status)).decode()
