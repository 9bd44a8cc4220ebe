"""A collection of mesh files mapped in parallel, locally or on a Dask cluster,
with the same outputs and summary as the command ``spherize batch``.

    import spherize.batch
    from dask.distributed import Client, LocalCluster

    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        summary = spherize.batch.run(["meshes/"], "out/", client=client)
    summary["counts"]     # {"ok": ..., "invalid": ..., ...}; out/summary.csv, out/summary.json

Each task maps one mesh by running the ``spherize`` command on it (``spherize
batch FILE -o OUTDIR``: installed with this package, or ``$SPHERIZE_COMMAND``),
so a task's outputs, its row, resume and failure isolation are exactly those
of the command: an invalid or unreadable mesh is a row, not an exception.
Outputs are written under temporary names and renamed, so a task that is
killed mid-way leaves nothing half-written, and a task that is run again (a
retry, or a resumed batch) skips an input whose outputs are complete and
valid. Every worker must see ``outdir`` and the inputs at the same paths (one
machine, or a shared file system).

With ``client=None`` the tasks run on a local pool of ``jobs`` processes.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Iterable, Optional, Union

#: The summary's columns, in the order of ``spherize batch`` (cli/src/batch.rs).
COLUMNS = [
    "file",
    "status",
    "message",
    "vertices",
    "faces",
    "time",
    "angle_distortion_mean",
    "area_distortion",
    "stretch_efficiency",
    "log_area_std",
    "area_ratio_std",
    "output",
    "resumed",
]
STATUSES = ["ok", "unreadable", "invalid", "failed", "out of memory", "crashed"]
MESH_EXTENSIONS = {".obj", ".off", ".ply", ".stl"}

PathLike = Union[str, os.PathLike]


def command() -> str:
    """The ``spherize`` command this package runs: ``$SPHERIZE_COMMAND``, the one
    installed beside this interpreter (by the wheel), then ``PATH``, then a
    developer's ``target/release/spherize`` in the repository."""
    env = os.environ.get("SPHERIZE_COMMAND")
    if env:
        return env
    exe = "spherize.exe" if sys.platform == "win32" else "spherize"
    candidates = [Path(sysconfig.get_path("scripts")) / exe]
    found = shutil.which(exe)
    if found:
        candidates.append(Path(found))
    repo = Path(__file__).resolve().parent.parent.parent
    if (repo / "Cargo.toml").is_file():
        candidates.append(repo / "target" / "release" / exe)
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    raise FileNotFoundError(
        "the spherize command is not installed: pip install the spherize package (it "
        "installs the command), or set SPHERIZE_COMMAND=/path/to/spherize. Tried: "
        + ", ".join(str(c) for c in candidates)
    )


def collect(inputs: Iterable[PathLike]) -> list[str]:
    """Files as given; folders searched recursively for .obj, .off, .ply and .stl,
    in sorted order (as ``spherize batch`` does)."""
    out: list[str] = []

    def walk(d: Path):
        for p in sorted(d.iterdir()):
            if p.is_dir():
                walk(p)
            elif p.suffix.lower() in MESH_EXTENSIONS:
                out.append(str(p))

    for p in inputs:
        p = Path(p)
        if p.is_dir():
            walk(p)
        else:
            out.append(str(p))
    return out


def map_file(path: str, outdir: str, args: tuple = (), exe: Optional[str] = None) -> dict:
    """One task: maps one file with ``spherize batch`` and returns its row (a dict
    with `COLUMNS`). Raises ``RuntimeError`` only when the command itself cannot
    run or prints no row (so that Dask retries the task)."""
    exe = exe or command()
    cmd = [exe, "batch", path, "-o", outdir, "-j", "1", "--rows-only", *args]
    p = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True)
    lines = [line for line in p.stdout.splitlines() if line.strip()]
    if p.returncode != 0 or len(lines) != 1:
        raise RuntimeError(
            f"{' '.join(cmd)} exited with {p.returncode}: {p.stderr.strip() or p.stdout.strip()}"
        )
    return json.loads(lines[0])


def _clashes(paths: list[str], outdir: str) -> dict[int, str]:
    """Index of each input whose report name an earlier input already has."""
    seen: dict[str, str] = {}
    out: dict[int, str] = {}
    for i, p in enumerate(paths):
        key = Path(p).stem
        if key in seen:
            out[i] = seen[key]
        else:
            seen[key] = p
    return out


def _clash_row(path: str, first: str, outdir: str) -> dict:
    row = {c: None for c in COLUMNS}
    row.update(
        file=path,
        status="failed",
        resumed=False,
        message=(
            f"its outputs {os.path.join(outdir, Path(path).stem + '.report.json')} would "
            f"overwrite those of {first} (same file name stem in one OUTDIR)"
        ),
    )
    return row


def _options_args(options: dict) -> tuple:
    args: list[str] = []
    for k, v in options.items():
        flag = "--" + k.replace("_", "-")
        if v is True:
            args.append(flag)
        elif v is False or v is None:
            continue
        else:
            args += [flag, str(v)]
    return tuple(args)


def write_summary(outdir: PathLike, rows: list[dict], options: Optional[dict] = None) -> dict:
    """Writes ``summary.csv`` and ``summary.json`` into ``outdir`` in the format of
    ``spherize batch`` and returns the summary."""
    outdir = Path(outdir)
    counts = {s: sum(r["status"] == s for r in rows) for s in STATUSES}
    counts["resumed"] = sum(bool(r["resumed"]) for r in rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow(
            [
                "" if r[c] is None else (str(r[c]).lower() if isinstance(r[c], bool) else r[c])
                for c in COLUMNS
            ]
        )
    from . import __version__

    summary = {
        "spherize_version": __version__,
        "options": dict(options or {}),
        "columns": COLUMNS,
        "counts": counts,
        "files": rows,
    }
    for name, text in (
        ("summary.csv", buf.getvalue()),
        ("summary.json", json.dumps(summary, indent=2) + "\n"),
    ):
        tmp = outdir / f".{name}.{os.getpid()}.tmp"
        tmp.write_text(text)
        os.replace(tmp, outdir / name)
    return summary


def run(
    inputs: Iterable[PathLike],
    outdir: PathLike,
    client=None,
    *,
    jobs: Optional[int] = None,
    retries: int = 3,
    threads: int = 1,
    **options,
) -> dict:
    """Maps every mesh of ``inputs`` (files or folders) into ``outdir``, one task
    per mesh, and writes ``outdir/summary.csv`` and ``summary.json`` (one row per
    input, in input order). Returns the summary (``counts``, ``files``).

    - ``client``: a ``dask.distributed.Client``; each task is submitted with
      ``retries`` (a task that raises is run again), and a task lost with a
      killed worker is rescheduled by the scheduler on another worker. Without a
      client, ``jobs`` local processes (default: one per core) run the tasks.
    - ``threads``: threads of each map's optimizer (default 1: the parallelism is
      across meshes).
    - ``options``: the command's per-map options by name, e.g. ``method="alexa"``,
      ``energy="conformal"``, ``area_weight=0.5``, ``err=0.02``, ``weld=True``,
      ``ignore_unreferenced=True``, ``relax_sweeps=12``, ``newton=True``, ``force=True``
      (map again even when complete).
    """
    paths = collect(inputs)
    if not paths:
        raise ValueError("no mesh file (.obj, .off, .ply, .stl) in inputs")
    outdir = os.path.abspath(os.fspath(outdir))
    os.makedirs(outdir, exist_ok=True)
    exe = command()
    args = _options_args({"threads": threads, **options})
    clashes = _clashes(paths, outdir)
    todo = [i for i in range(len(paths)) if i not in clashes]
    rows: list[Optional[dict]] = [None] * len(paths)
    for i, first in clashes.items():
        rows[i] = _clash_row(paths[i], first, outdir)
    if client is not None:
        run_id = uuid.uuid4().hex[:8]
        futures = client.map(
            map_file,
            [paths[i] for i in todo],
            outdir=outdir,
            args=args,
            exe=exe,
            retries=retries,
            pure=False,
            key=[f"spherize-{run_id}-{i}-{os.path.basename(paths[i])}" for i in todo],
        )
        for i, r in zip(todo, client.gather(futures)):
            rows[i] = r
    else:
        with ThreadPoolExecutor(max_workers=jobs or os.cpu_count() or 1) as pool:
            for i, r in zip(todo, pool.map(lambda i: map_file(paths[i], outdir, args, exe), todo)):
                rows[i] = r
    return write_summary(outdir, [r for r in rows if r is not None], {"threads": threads, **options})
