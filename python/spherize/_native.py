"""ctypes view of the C ABI in ``include/spherize.h``: the structs (field for
field, in the header's order and types), the signature of every exported
function, and how the shared library is found.

Search order for the shared library (the first that exists and loads wins):

1. ``$SPHERIZE_LIBRARY``: a path to the library file (or to a folder holding
   it).  When set, it must load: a wrong path is an error, not a fallback.
2. This package's own folder (a wheel or an add-on that bundles the library).
3. The system: ``ctypes.util.find_library("spherize")``, then
   ``libspherize.so.0`` / ``libspherize.so`` (``.dylib`` / ``.dll`` elsewhere)
   through the dynamic loader's usual search (``LD_LIBRARY_PATH``, ldconfig).
4. For developers working in the repository: ``$CARGO_TARGET_DIR/release``,
   ``<repo>/target/release``, then the same with ``debug``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
import threading
from ctypes import (
    CFUNCTYPE,
    POINTER,
    Structure,
    c_char,
    c_char_p,
    c_double,
    c_int,
    c_int32,
    c_int64,
    c_size_t,
    c_uint32,
    c_uint64,
    c_void_p,
)
from pathlib import Path as _FsPath

from .constants import HEADER_VERSION
from .errors import LibraryNotFoundError

# typedef int (*spherize_progress_fn)(double fraction, uint32_t stage, void *user_data);
PROGRESS_FN = CFUNCTYPE(c_int, c_double, c_uint32, c_void_p)


class spherize_options(Structure):
    _fields_ = [
        ("struct_size", c_size_t),
        ("method", c_uint32),
        ("curvature", c_uint32),
        ("err", c_double),
        ("dist", c_double),
        ("iterations", c_uint32),
        ("max_rounds", c_uint32),
        ("relax_sweeps", c_uint32),
        ("alexa_iterations", c_uint32),
        ("flags", c_uint32),
        ("progress", PROGRESS_FN),
        ("user_data", c_void_p),
        ("energy", c_uint32),
        ("area_weight", c_double),
        ("threads", c_uint32),
    ]


class spherize_report(Structure):
    _fields_ = [
        ("struct_size", c_size_t),
        ("input_vertices", c_uint64),
        ("input_faces", c_uint64),
        ("unreferenced_vertices", c_uint64),
        ("simplified_vertices", c_uint64),
        ("simplified_faces", c_uint64),
        ("collapses", c_uint64),
        ("fallback_collapses", c_uint64),
        ("base_vertices", c_uint64),
        ("flatten_moves", c_uint64),
        ("flatten_rounds", c_uint64),
        ("invisible_faces_after_flatten", c_uint64),
        ("splits", c_uint64),
        ("relax_moves", c_uint64),
        ("path", c_uint32),
        ("hausdorff", c_double),
        ("hausdorff_input_to_simplified", c_double),
        ("hausdorff_simplified_to_input", c_double),
        ("angle_distortion_sum", c_double),
        ("angle_distortion_mean", c_double),
        ("area_distortion", c_double),
        ("flipped_faces", c_uint64),
        ("degenerate_faces", c_uint64),
        ("time_validate", c_double),
        ("time_normalize", c_double),
        ("time_simplify", c_double),
        ("time_flatten", c_double),
        ("time_project", c_double),
        ("time_reinsert", c_double),
        ("time_relax", c_double),
        ("time_certify", c_double),
        ("time_total", c_double),
        ("stretch_efficiency", c_double),
        ("area_ratio_std", c_double),
        ("log_area_std", c_double),
        ("area_weight", c_double),
        ("optimize_levels", c_uint64),
        ("optimize_iterations", c_uint64),
        ("rebalance_iterations", c_uint64),
    ]


class spherize_distortion(Structure):
    _fields_ = [
        ("struct_size", c_size_t),
        ("angle_sum", c_double),
        ("angle_mean", c_double),
        ("area", c_double),
        ("flipped", c_uint64),
        ("degenerate", c_uint64),
        ("covering_degree", c_int64),
        ("log_area_mean", c_double),
        ("log_area_std", c_double),
        ("angle_error_mean_deg", c_double),
        ("conformal_mean", c_double),
        ("conformal_max", c_double),
        ("stretch_efficiency", c_double),
        ("area_ratio_std", c_double),
    ]


_status = c_uint32  # spherize_status is a uint32_t in C before C23
_pd = POINTER(c_double)
_pu32 = POINTER(c_uint32)
_psize = POINTER(c_size_t)

#: name -> (restype, argtypes) of every function exported by the header.
SIGNATURES = {
    "spherize_options_init": (_status, [POINTER(spherize_options), c_size_t]),
    "spherize_map": (
        _status,
        [
            _pd,  # positions
            c_size_t,  # position_stride
            c_size_t,  # vertex_count
            _pu32,  # triangles
            c_size_t,  # triangle_count
            POINTER(spherize_options),  # options
            _pd,  # out_sphere
            POINTER(spherize_report),  # out_report
        ],
    ),
    "spherize_validate": (
        _status,
        [
            _pd,
            c_size_t,
            c_size_t,
            _pu32,
            c_size_t,
            POINTER(spherize_options),
            POINTER(c_int32),  # out_orientation
            _psize,  # out_unreferenced_count
        ],
    ),
    "spherize_simplify": (
        _status,
        [
            _pd,
            c_size_t,
            c_size_t,
            _pu32,
            c_size_t,
            POINTER(spherize_options),
            c_size_t,  # vertex_capacity
            c_size_t,  # triangle_capacity
            _psize,  # out_vertex_count
            _psize,  # out_triangle_count
            _pd,  # out_positions
            _pu32,  # out_vertex_ids
            _pu32,  # out_triangles
        ],
    ),
    "spherize_measure": (
        _status,
        [
            _pd,
            c_size_t,
            c_size_t,
            _pu32,
            c_size_t,
            _pd,  # sphere
            c_size_t,  # sphere_stride
            POINTER(spherize_distortion),
        ],
    ),
    "spherize_last_error_message": (c_size_t, [POINTER(c_char), c_size_t]),
    "spherize_status_name": (c_char_p, [c_uint32]),
    "spherize_version": (c_char_p, [_pu32, _pu32, _pu32]),
}


def _library_file_names() -> list[str]:
    if sys.platform == "win32":
        return ["spherize.dll"]
    if sys.platform == "darwin":
        return ["libspherize.dylib", "libspherize.0.dylib"]
    major = HEADER_VERSION[0]
    return ["libspherize.so", f"libspherize.so.{major}"]


def _candidates() -> list[tuple[str, str]]:
    """(origin, path or loader name) in search order, after $SPHERIZE_LIBRARY."""
    names = _library_file_names()
    out: list[tuple[str, str]] = []
    here = _FsPath(__file__).resolve().parent
    out += [("package folder", str(here / n)) for n in names]
    found = ctypes.util.find_library("spherize")
    if found:
        out.append(("system (find_library)", found))
    out += [("system (loader)", n) for n in reversed(names)]
    repo = here.parent.parent
    target_dirs = []
    if os.environ.get("CARGO_TARGET_DIR"):
        target_dirs.append(_FsPath(os.environ["CARGO_TARGET_DIR"]))
    if (repo / "Cargo.toml").is_file():
        target_dirs.append(repo / "target")
    for t in target_dirs:
        for profile in ("release", "debug"):
            out += [(f"developer build ({profile})", str(t / profile / n)) for n in names]
    return out


def _declare(lib: ctypes.CDLL) -> ctypes.CDLL:
    for name, (restype, argtypes) in SIGNATURES.items():
        f = getattr(lib, name)
        f.restype = restype
        f.argtypes = argtypes
    return lib


_lock = threading.Lock()
_lib: ctypes.CDLL | None = None
_lib_path: str | None = None


def _load_from(path: str) -> ctypes.CDLL:
    lib = ctypes.CDLL(path)
    missing = [n for n in SIGNATURES if not hasattr(lib, n)]
    if missing:
        raise LibraryNotFoundError(f"{path} is not libspherize: it lacks {', '.join(missing)}")
    return _declare(lib)


def _check_version(lib: ctypes.CDLL, path: str) -> None:
    major, minor, patch = c_uint32(), c_uint32(), c_uint32()
    lib.spherize_version(ctypes.byref(major), ctypes.byref(minor), ctypes.byref(patch))
    if major.value != HEADER_VERSION[0]:
        raise LibraryNotFoundError(
            f"{path} is libspherize {major.value}.{minor.value}.{patch.value} but this binding "
            f"needs ABI version {HEADER_VERSION[0]}.x (set SPHERIZE_LIBRARY to a matching library)"
        )


def library() -> ctypes.CDLL:
    """The loaded shared library (loaded on first use; see the module docstring)."""
    global _lib, _lib_path
    if _lib is not None:
        return _lib
    with _lock:
        if _lib is not None:
            return _lib
        env = os.environ.get("SPHERIZE_LIBRARY")
        tried: list[str] = []
        if env:
            p = _FsPath(env)
            paths = [str(p / n) for n in _library_file_names()] if p.is_dir() else [env]
            for path in paths:
                try:
                    lib = _load_from(path)
                except OSError as e:
                    tried.append(f"  $SPHERIZE_LIBRARY: {path}: {e}")
                    continue
                _check_version(lib, path)
                _lib, _lib_path = lib, path
                return lib
            raise LibraryNotFoundError(
                "SPHERIZE_LIBRARY is set but does not name a loadable libspherize:\n"
                + "\n".join(tried)
            )
        for origin, path in _candidates():
            if os.sep in path and not os.path.exists(path):
                tried.append(f"  {origin}: {path}: no such file")
                continue
            try:
                lib = _load_from(path)
            except OSError as e:
                tried.append(f"  {origin}: {path}: {e}")
                continue
            _check_version(lib, path)
            _lib, _lib_path = lib, path
            return lib
        raise LibraryNotFoundError(
            "cannot find the shared library libspherize. Build it with `cargo build --release` "
            "in the spherize repository and set SPHERIZE_LIBRARY=/path/to/libspherize.so, or "
            "install it on the system. Tried:\n" + "\n".join(tried)
        )


def library_path() -> str:
    """The path (or loader name) the shared library was loaded from."""
    library()
    assert _lib_path is not None
    return _lib_path


def last_error_message() -> str:
    """The message of the last failure on this thread (``spherize_last_error_message``)."""
    lib = library()
    n = lib.spherize_last_error_message(None, 0)
    buf = ctypes.create_string_buffer(n + 1)
    lib.spherize_last_error_message(buf, n + 1)
    return buf.value.decode("utf-8", errors="replace")
