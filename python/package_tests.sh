#!/usr/bin/env bash
# The Python package as a user gets it, tested for real:
#
#   1. `pip wheel ./python` (scikit-build-core driving the repository's CMake,
#      which runs cargo; its cargo folder is kept in the work folder, so a warm
#      run rebuilds nothing);
#   2. a FRESH virtual environment, the wheel installed into it, then with no
#      SPHERIZE_LIBRARY: import spherize, map a mesh, run the installed command;
#   3. a virtual environment with the real trimesh, pymeshlab, dask.distributed
#      (installed from PyPI when missing, kept between runs) and the wheel:
#      pytest python/integration_tests (map_trimesh, map_meshset, spherize.batch
#      on a LocalCluster with a worker killed mid-run).
#
#   python/package_tests.sh [pytest args...]
#
# Work folder: ${SPHERIZE_BUILD_DIR:-build}/python-package. Python: $PYTHON or python3
# (needs the venv module: python3-venv is installed with apt-get when missing and root).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
work="${SPHERIZE_BUILD_DIR:-$repo/build}/python-package"
py="${PYTHON:-python3}"
mkdir -p "$work"

say() { echo "python/package_tests.sh: $*"; }

if ! "$py" -c 'import venv, ensurepip' >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        say "installing python3-venv with apt-get"
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q -o DPkg::Lock::Timeout=600 python3-venv ||
            { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q python3-venv; }
    fi
    "$py" -c 'import venv, ensurepip' >/dev/null 2>&1 ||
        { say "$py has no venv module: apt-get install python3-venv"; exit 1; }
fi

# A Python with no variable pointing at the repository's library or command.
clean_env=(env -u SPHERIZE_LIBRARY -u SPHERIZE_COMMAND -u PYTHONPATH -u CARGO_TARGET_DIR)

# 1. The wheel. A build venv only to run pip (a recent pip for config settings);
#    the build itself is isolated, as for a user.
if [ ! -x "$work/build-env/bin/pip" ]; then
    "$py" -m venv "$work/build-env"
    "$work/build-env/bin/python" -m pip install -q --upgrade pip
fi
rm -rf "$work/dist"
say "pip wheel ./python"
start=$(date +%s)
# The wheel's cargo builds in a folder of its own, kept between runs: target/ is
# rebuilt by the other sections with other profile settings (debug assertions),
# which would make every wheel build recompile the crate and the command.
(cd "$repo" && "${clean_env[@]}" "$work/build-env/bin/python" -m pip wheel -q --no-deps ./python \
    -w "$work/dist" -C "cmake.define.SPHERIZE_CARGO_TARGET_DIR=$work/cargo")
wheel="$(ls "$work"/dist/spherize-*.whl)"
say "built $(basename "$wheel") ($(du -k "$wheel" | cut -f1) KiB) in $(($(date +%s) - start)) s"

# 2. A fresh venv: install, import, map, the command.
rm -rf "$work/fresh"
"$py" -m venv "$work/fresh"
"$work/fresh/bin/python" -m pip install -q "$wheel"
mkdir -p "$work/run"
cd "$work/run"
"${clean_env[@]}" "$work/fresh/bin/python" - <<'PY'
import os, sys, sysconfig
from pathlib import Path
import numpy as np
import spherize

site = Path(sysconfig.get_paths()["purelib"]).resolve()
assert Path(spherize.__file__).resolve().is_relative_to(site), spherize.__file__
# An octahedron refined twice and pushed out of round: 66 vertices, 128 faces.
v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
f = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]
for _ in range(2):
    v = list(map(tuple, v)); index = {p: i for i, p in enumerate(v)}; g = []
    def mid(a, b):
        p = tuple((np.array(v[a]) + np.array(v[b])) / 2)
        if p not in index:
            index[p] = len(v); v.append(p)
        return index[p]
    for a, b, c in f:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        g += [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
    v, f = np.array(v), g
v = v * np.array([3.0, 1.0, 0.5]) + 0.1 * np.sin(5 * v)
f = np.array(f)
sphere, report = spherize.map(v, f)
d = spherize.measure(v, f, sphere)
assert np.allclose(np.linalg.norm(sphere, axis=1), 1) and d.flipped == 0 and d.covering_degree == 1
print(f"fresh venv: spherize {spherize.version()} from {spherize.library_path()}")
print(f"fresh venv: mapped {len(v)} vertices, {len(f)} faces: one-to-one, D_A mean {d.angle_mean:.4f}")
lib = Path(spherize.library_path()).resolve()
assert lib.parent == Path(spherize.__file__).resolve().parent, lib
PY
"${clean_env[@]}" "$work/fresh/bin/spherize" --version
"${clean_env[@]}" "$work/fresh/bin/spherize" -q -o "$work/run/demo.obj"
say "fresh venv: the installed spherize command maps its demo"

# 3. trimesh, pymeshlab, dask.distributed.
env_dir="$work/integrations-env"
[ -x "$env_dir/bin/python" ] || "$py" -m venv "$env_dir"
if ! "$env_dir/bin/python" -c 'import numpy, pytest, trimesh, pymeshlab, dask.distributed, PIL' >/dev/null 2>&1; then
    say "installing numpy pytest trimesh pymeshlab dask[distributed] pillow from PyPI"
    "$env_dir/bin/python" -m pip install -q --upgrade pip
    "$env_dir/bin/python" -m pip install -q numpy pytest trimesh pymeshlab "dask[distributed]" pillow
fi
"$env_dir/bin/python" -m pip install -q --no-deps --force-reinstall "$wheel"
"$env_dir/bin/python" -c 'import sys, numpy, trimesh, pymeshlab, dask, distributed
print("integrations: Python", sys.version.split()[0], "numpy", numpy.__version__, "trimesh", trimesh.__version__,
      "pymeshlab", getattr(pymeshlab, "__version__", "?"), "dask", dask.__version__, "distributed", distributed.__version__)'
cd "$here/integration_tests"
[ "$#" -gt 0 ] || set -- .
PYTHONDONTWRITEBYTECODE=1 exec "${clean_env[@]}" "$env_dir/bin/python" -m pytest -q -p no:cacheprovider -rs "$@"
