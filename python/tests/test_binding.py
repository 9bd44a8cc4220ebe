"""The ctypes mirror of the C ABI against include/spherize.h and the loaded library:
struct layouts, every function's signature, enums and constants, library search."""

import ctypes
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import spherize
from spherize import _native
from spherize.constants import Curvature, Energy, Flag, Method, Path as SpPath, Stage

from conftest import PYTHON_DIR

C_TYPES = {
    "size_t": ctypes.c_size_t,
    "uint32_t": ctypes.c_uint32,
    "uint64_t": ctypes.c_uint64,
    "int64_t": ctypes.c_int64,
    "double": ctypes.c_double,
    "void *": ctypes.c_void_p,
    "spherize_progress_fn": _native.PROGRESS_FN,
}


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def header_structs(text):
    out = {}
    for name, body in re.findall(r"typedef struct (\w+) \{(.*?)\} \1;", strip_comments(text), re.S):
        fields = []
        for decl in body.split(";"):
            decl = " ".join(decl.split())
            if not decl:
                continue
            m = re.fullmatch(r"(.+?)\s*\b(\w+)", decl)
            fields.append((m.group(2), m.group(1).strip().replace(" *", " *")))
        out[name] = fields
    return out


def header_functions(text):
    code = strip_comments(text)
    return {
        name: [p.strip() for p in params.split(",")]
        for name, params in re.findall(r"^[\w ]+?\**\s*\b(spherize_\w+)\(([^)]*)\);", code, re.M | re.S)
    }


def header_enum(text, name):
    body = re.search(r"enum %s\b[^{]*\{(.*?)\};" % name, strip_comments(text), re.S).group(1)
    return {k: int(v) for k, v in re.findall(r"(SPHERIZE_\w+)\s*=\s*(\d+)", body)}


def header_defines(text):
    return {k: int(v) for k, v in re.findall(r"#define (SPHERIZE_\w+) (\d+)", text)}


@pytest.mark.parametrize(
    "struct", [_native.spherize_options, _native.spherize_report, _native.spherize_distortion]
)
def test_struct_mirrors_header_field_for_field(header_text, struct):
    fields = header_structs(header_text)[struct.__name__]
    assert [n for n, _ in fields] == [n for n, _ in struct._fields_]
    for (name, ctype), (_, ours) in zip(fields, struct._fields_):
        assert C_TYPES[ctype] is ours, f"{struct.__name__}.{name}: header {ctype}, binding {ours}"


def test_options_size_equals_the_librarys():
    lib = _native.library()
    o = _native.spherize_options()
    n = ctypes.sizeof(o)
    assert lib.spherize_options_init(ctypes.byref(o), n) == spherize.Status.OK
    assert o.struct_size == n
    # The library refuses a struct larger than its own: so sizes are equal.
    big = ctypes.create_string_buffer(n + 8)
    assert lib.spherize_options_init(ctypes.cast(big, ctypes.POINTER(_native.spherize_options)), n + 1) == (
        spherize.Status.INVALID_OPTION
    )


@pytest.mark.parametrize("which", ["report", "distortion"])
def test_output_struct_sizes_equal_the_librarys(which):
    from meshes import icosahedron

    v, f = icosahedron()
    lib = _native.library()
    tris = (ctypes.c_uint32 * f.size)(*f.ravel().tolist())
    pos = (ctypes.c_double * v.size)(*v.ravel().tolist())
    out = (ctypes.c_double * v.size)()
    cls = _native.spherize_report if which == "report" else _native.spherize_distortion
    buf = ctypes.create_string_buffer(ctypes.sizeof(cls) + 8)
    s = ctypes.cast(buf, ctypes.POINTER(cls))

    def call():
        if which == "report":
            return lib.spherize_map(pos, 0, len(v), tris, len(f), None, out, s)
        return lib.spherize_measure(pos, 0, len(v), tris, len(f), pos, 0, s)

    s[0].struct_size = ctypes.sizeof(cls)
    assert call() == spherize.Status.OK, _native.last_error_message()
    s[0].struct_size = ctypes.sizeof(cls) + 1
    assert call() == spherize.Status.INVALID_OPTION
    assert "struct_size" in _native.last_error_message()


def test_every_exported_function_is_declared(header_text):
    functions = header_functions(header_text)
    assert set(functions) == set(_native.SIGNATURES)
    lib = _native.library()
    for name, params in functions.items():
        f = getattr(lib, name)
        assert f.argtypes is not None and f.restype is not None, name
        assert len(f.argtypes) == len(params), name
        assert f.argtypes == _native.SIGNATURES[name][1]


def test_status_enum_matches_header_and_library(header_text):
    values = header_enum(header_text, "spherize_status")
    assert values == {s.c_name: int(s) for s in spherize.Status}
    for s in spherize.Status:
        assert spherize.status_name(s) == s.c_name
    assert spherize.status_name(len(spherize.Status)) == "SPHERIZE_UNKNOWN_STATUS"


def test_constants_match_header(header_text):
    stages = header_enum(header_text, "spherize_stage")
    assert stages == {f"SPHERIZE_STAGE_{s.name}": int(s) for s in Stage}
    paths = header_enum(header_text, "spherize_path")
    assert paths == {f"SPHERIZE_PATH_{p.name}": int(p) for p in SpPath}
    d = header_defines(header_text)
    for prefix, enum in [("METHOD", Method), ("CURVATURE", Curvature), ("ENERGY", Energy), ("FLAG", Flag)]:
        ours = {f"SPHERIZE_{prefix}_{m.name}": int(m) for m in enum}
        assert {k: v for k, v in d.items() if k.startswith(f"SPHERIZE_{prefix}_")} == ours
    assert (d["SPHERIZE_VERSION_MAJOR"], d["SPHERIZE_VERSION_MINOR"], d["SPHERIZE_VERSION_PATCH"]) == (
        spherize.HEADER_VERSION
    )


def test_options_init_defaults_of_the_new_fields():
    o = _native.spherize_options()
    ctypes.memset(ctypes.byref(o), 0x5A, ctypes.sizeof(o))
    assert _native.library().spherize_options_init(ctypes.byref(o), ctypes.sizeof(o)) == spherize.Status.OK
    assert (o.energy, o.area_weight, o.threads) == (Energy.BALANCED, 0.0, 0)
    assert o.relax_sweeps == 4
    # a struct of the size before `energy` (an older header): the new fields are not written
    o = _native.spherize_options()
    ctypes.memset(ctypes.byref(o), 0x5A, ctypes.sizeof(o))
    before = _native.spherize_options.energy.offset
    assert _native.library().spherize_options_init(ctypes.byref(o), before) == spherize.Status.OK
    assert o.struct_size == before and o.energy == 0x5A5A5A5A
    # ... and of the size before `threads`
    o = _native.spherize_options()
    ctypes.memset(ctypes.byref(o), 0x5A, ctypes.sizeof(o))
    before = _native.spherize_options.threads.offset
    assert _native.library().spherize_options_init(ctypes.byref(o), before) == spherize.Status.OK
    assert o.struct_size == before and o.energy == Energy.BALANCED and o.threads == 0x5A5A5A5A


def test_version():
    major, minor, patch = spherize.version_info()
    assert spherize.version() == f"{major}.{minor}.{patch}"
    assert major == spherize.HEADER_VERSION[0]


def test_report_and_distortion_dataclasses_have_the_struct_fields():
    from dataclasses import fields

    for cls, struct in [(spherize.Report, _native.spherize_report), (spherize.Distortion, _native.spherize_distortion)]:
        assert [f.name for f in fields(cls)] == [n for n, _ in struct._fields_[1:]]


def test_last_error_message_is_per_call_and_complete():
    v, f = __import__("meshes").icosahedron()
    with pytest.raises(spherize.InvalidMeshError) as e:
        spherize.validate(v, f[:-1])
    assert e.value.message == _native.last_error_message()
    assert len(e.value.message) > 20


# --- Library search order: each in a fresh interpreter -------------------------------

def _run(code, env_extra, cwd, pythonpath):
    env = {k: v for k, v in os.environ.items() if k not in ("SPHERIZE_LIBRARY", "CARGO_TARGET_DIR")}
    env.update(env_extra)
    env["PYTHONPATH"] = str(pythonpath)
    env["LD_LIBRARY_PATH"] = ""
    return subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, text=True)


def _loaded_library_file():
    path = Path(spherize.library_path())
    if not path.is_file():
        pytest.skip(f"the library was loaded by the system loader ({path}), not from a file")
    return path.resolve()


def test_search_env_variable_file_and_folder(tmp_path):
    lib = _loaded_library_file()
    code = "import spherize; print(spherize.library_path()); print(spherize.version())"
    r = _run(code, {"SPHERIZE_LIBRARY": str(lib)}, tmp_path, PYTHON_DIR)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0] == str(lib)
    folder = tmp_path / "libdir"
    folder.mkdir()
    shutil.copy(lib, folder / "libspherize.so")
    r = _run(code, {"SPHERIZE_LIBRARY": str(folder)}, tmp_path, PYTHON_DIR)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0] == str(folder / "libspherize.so")


def test_search_env_variable_wrong_path_is_an_error(tmp_path):
    code = "import spherize\ntry:\n    spherize.version()\nexcept spherize.LibraryNotFoundError as e:\n    print('NOTFOUND', e)"
    r = _run(code, {"SPHERIZE_LIBRARY": str(tmp_path / "nope.so")}, tmp_path, PYTHON_DIR)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("NOTFOUND") and "nope.so" in r.stdout


def test_search_package_folder_then_not_found(tmp_path):
    lib = _loaded_library_file()
    pkg = tmp_path / "site" / "spherize"
    shutil.copytree(PYTHON_DIR / "spherize", pkg, ignore=shutil.ignore_patterns("__pycache__", "*.so*"))
    code = "import spherize\ntry:\n    print(spherize.library_path())\nexcept spherize.LibraryNotFoundError as e:\n    print('NOTFOUND', e)"
    # Outside the repository, with no library anywhere: a clear error naming what was tried.
    r = _run(code, {}, tmp_path, tmp_path / "site")
    assert r.returncode == 0, r.stderr
    if not r.stdout.startswith("NOTFOUND"):
        pytest.skip(f"a libspherize is installed on this system ({r.stdout.strip()})")
    assert "SPHERIZE_LIBRARY" in r.stdout and "package folder" in r.stdout
    # The package's own folder.
    shutil.copy(lib, pkg / "libspherize.so")
    r = _run(code, {}, tmp_path, tmp_path / "site")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(pkg / "libspherize.so")


def test_search_developer_build_in_the_repository(tmp_path):
    from conftest import REPO

    builds = [REPO / "target" / p / "libspherize.so" for p in ("release", "debug")]
    if not any(b.is_file() for b in builds):
        pytest.skip("no developer build in target/release or target/debug")
    code = "import spherize; print(spherize.library_path())"
    r = _run(code, {}, tmp_path, PYTHON_DIR)
    assert r.returncode == 0, r.stderr
    got = r.stdout.strip()
    if not got.startswith(str(REPO / "target")):
        pytest.skip(f"a system libspherize is found first ({got})")
    assert got == str(next(b for b in builds if b.is_file()))


def test_every_symbol_the_library_exports_is_declared():
    nm = shutil.which("nm")
    path = Path(spherize.library_path())
    if nm is None or not path.is_file() or sys.platform != "linux":
        pytest.skip("needs nm and a library file on Linux")
    out = subprocess.run([nm, "-D", "--defined-only", str(path)], capture_output=True, text=True, check=True)
    exported = {line.split()[-1] for line in out.stdout.splitlines() if " T " in line}
    assert {s for s in exported if s.startswith("spherize_")} == set(_native.SIGNATURES)
