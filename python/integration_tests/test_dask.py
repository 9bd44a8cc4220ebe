"""spherize.batch.run on a dask.distributed LocalCluster of 2 worker
processes, one of them killed mid-run: the batch still completes, with the
summary of the command `spherize batch`."""

import csv
import json
import os
import signal
import subprocess
import threading
import time

import pytest
from conftest import blob, shared_meshes, write_obj
from dask.distributed import Client, LocalCluster

import spherize
import spherize.batch


def inputs(tmp_path):
    """Generated meshes (long enough to be killed in the middle of), a broken
    file and an open mesh; and every shared mesh, valid and invalid, when present."""
    d = tmp_path / "in"
    d.mkdir()
    for i in range(4):
        v, f = blob(level=5, seed=i)
        write_obj(d / f"blob{i}.obj", v, f)
    (d / "broken.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
    v, f = blob(level=2)
    write_obj(d / "open.obj", v, f[1:])
    paths = [d]
    shared = shared_meshes()
    if shared is not None:
        paths += [shared / "valid", shared / "invalid"]
    return paths


def expected_status(path):
    name = os.path.basename(path)
    if name == "broken.obj":
        return "unreadable"  # line 3: the face uses vertex 3 but the file has 2
    if name == "open.obj" or "/invalid/" in path:
        return "invalid"
    return "ok"


def test_batch_on_dask_survives_a_killed_worker(tmp_path):
    paths = inputs(tmp_path)
    files = spherize.batch.collect(paths)
    out = tmp_path / "out"
    killed = {}
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, Client(cluster) as client:
        result = {}

        def go():
            try:
                result["summary"] = spherize.batch.run(paths, out, client=client)
            except BaseException as e:  # noqa: BLE001 - reported below
                result["error"] = e

        t = threading.Thread(target=go)
        t.start()
        # Kill a worker while it is mapping a mesh (a task in processing on it).
        deadline = time.time() + 120
        while time.time() < deadline and "summary" not in result and "error" not in result:
            busy = {w: ts for w, ts in client.processing().items() if ts}
            if busy:
                addr = sorted(busy)[0]
                pids = client.run(os.getpid, workers=[addr])
                killed = {"address": addr, "pid": pids[addr], "tasks": list(busy[addr])}
                # Let the task get well into its map.
                time.sleep(0.5)
                os.kill(killed["pid"], signal.SIGKILL)
                break
            time.sleep(0.05)
        t.join(timeout=300)
        assert not t.is_alive(), "the batch did not finish"
        assert "error" not in result, result.get("error")
        assert killed, "no worker was ever busy"
        # The killed process is gone; the cluster replaced it.
        with pytest.raises(ProcessLookupError):
            os.kill(killed["pid"], 0)
        alive = client.run(os.getpid)
        assert killed["pid"] not in alive.values()

    summary = result["summary"]
    rows = summary["files"]
    assert [r["file"] for r in rows] == files, "one row per input, in order"
    for r in rows:
        assert r["status"] == expected_status(r["file"]), r
        if r["status"] == "ok":
            assert os.path.isfile(r["output"]) and r["vertices"] > 0 and r["time"] > 0
        else:
            assert r["message"], r
    bad = {os.path.basename(r["file"]): r["message"] for r in rows if r["status"] != "ok"}
    assert "SPHERIZE_OPEN_BOUNDARY" in bad["open.obj"], bad
    assert "broken.obj:3: the face uses vertex 3 but the file has 2 vertices" in bad["broken.obj"]
    # Nothing half-written left behind: the mapping process orphaned by the
    # killed worker writes only its own temporary names and renames them when
    # complete (or is gone); wait for it.
    deadline = time.time() + 120
    while [n for n in os.listdir(out) if ".tmp." in n] and time.time() < deadline:
        time.sleep(0.2)
    assert not [n for n in os.listdir(out) if ".tmp." in n]

    # The same summary files as the command's, row for row.
    with open(out / "summary.csv") as fh:
        table = list(csv.DictReader(fh))
    assert list(table[0].keys()) == spherize.batch.COLUMNS
    assert [t["status"] for t in table] == [r["status"] for r in rows]
    with open(out / "summary.json") as fh:
        assert json.load(fh)["counts"] == summary["counts"]
    # The command on the same OUTDIR finds every output complete and valid
    # (it re-reads and certifies them) and writes the same summary.
    subprocess.run(
        [spherize.batch.command(), "batch", *map(str, paths), "-o", str(out), "-j", "2", "-q"],
        check=True,
    )
    with open(out / "summary.csv") as fh:
        cmd_table = list(csv.DictReader(fh))
    assert list(cmd_table[0].keys()) == list(table[0].keys())
    def cells(t):
        nums = ("vertices", "faces", "time", "angle_distortion_mean", "area_distortion")
        return (t["file"], t["status"], t["output"]) + tuple(
            float(t[k]) if t[k] else None for k in nums
        )

    assert [cells(t) for t in cmd_table] == [cells(t) for t in table]
    assert all(t["resumed"] == "true" for t in cmd_table if t["status"] == "ok")

    # Resumed: a second run on a local pool maps nothing again.
    again = spherize.batch.run(paths, out, jobs=2)
    assert all(r["resumed"] for r in again["files"] if r["status"] == "ok")
    assert again["counts"]["resumed"] == summary["counts"]["ok"]

