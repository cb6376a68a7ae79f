"""Sweeps on Dask: every point of a sweep file on a LocalCluster or a cluster by address.

FMUs travel to the workers by content (scattered once, written to a sha256-named file in the
worker's temp folder), so workers need no shared filesystem. Each finished point is one
atomic file ``DIR/points/<key>.json`` (the key hashes the point, the FMUs' contents, the
analysis and the version): a rerun skips every valid point file and computes the rest.
``results.csv`` / ``results.json`` and a plot are rewritten from the point files at the end,
also after an interrupt. A point that fails, whose worker dies (a crashing FMU), or that runs
past ``point_timeout`` (then each point runs in a child process on its worker) is recorded
``failed`` with the reason; the others go on.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from ..master.output import atomic_write_text, ensure_dir
from .sweep_file import SweepSpec, point_key, sha256_of
from .sweep_point import evaluate
from .sweep_results import write_results


@dataclass(frozen=True)
class Engine:
    """Where the points run: ``workers`` local processes, or the cluster at ``scheduler``."""

    workers: int | None = None
    scheduler: str | None = None
    point_timeout_s: float | None = None
    fresh: bool = False


def _materialize(sha: str, blob: bytes) -> str:
    """The FMU ``blob`` as a file on this worker (written once per content)."""
    folder = Path(tempfile.gettempdir()) / "buscosim_sweep_fmus"
    folder.mkdir(exist_ok=True)
    path = folder / f"{sha}.fmu"
    if not path.is_file() or path.stat().st_size != len(blob):
        tmp = folder / f".{sha}.{os.getpid()}.tmp"
        tmp.write_bytes(blob)
        os.replace(tmp, path)
    return str(path)


def run_point(payload: dict, joint_blob: bytes, vehicle_blob: bytes | None,
              timeout_s: float | None) -> dict:
    """A Dask task: materialize the FMUs, run the point (isolated when a timeout is set)."""
    if payload["analysis"] != "noop":
        payload = dict(payload, joint_fmu=_materialize(payload["joint_sha"], joint_blob))
        if vehicle_blob is not None:
            payload["vehicle_fmu"] = _materialize(payload["vehicle_sha"], vehicle_blob)
    if timeout_s is None:
        return evaluate(payload)
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "cosim.studies.sweep_point"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        stdout, stderr = proc.communicate(json.dumps(payload), timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)          # the point and its FMU workers
        proc.communicate()
        return {"status": "failed", "error": f"timed out after {timeout_s:g} s (--point-timeout)",
                "wall_s": time.perf_counter() - t0}
    r = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    if r.returncode != 0 or not r.stdout.strip():
        how = f"signal {-r.returncode}" if r.returncode < 0 else f"exit code {r.returncode}"
        return {"status": "failed", "error": f"the point's process crashed ({how}): "
                f"{r.stderr.strip()[-300:]}", "wall_s": time.perf_counter() - t0}
    return json.loads(r.stdout)


def _client(engine: Engine):
    import dask
    from distributed import Client, LocalCluster
    dask.config.set({"distributed.scheduler.allowed-failures": 1,    # a crash: fail the point
                     "distributed.worker.daemon": False})
    if engine.scheduler:
        return Client(engine.scheduler, timeout=30), None
    cluster = LocalCluster(n_workers=engine.workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, dashboard_address=None, silence_logs=50)
    return Client(cluster), cluster


def _pending(spec: SweepSpec, out: Path, fresh: bool) -> tuple[list, dict]:
    shas = {p: sha256_of(p) for p in {pt["joint"] for pt in spec.points}}
    if spec.analysis == "gust":
        shas[spec.vehicle_fmu] = sha256_of(spec.vehicle_fmu)
    todo = []
    for point in spec.points:
        key = point_key(spec, point, shas)
        path = out / "points" / f"{key}.json"
        if fresh:
            path.unlink(missing_ok=True)
        elif _valid(path, key):
            continue
        todo.append((key, point))
    return todo, shas


def _valid(path: Path, key: str) -> bool:
    try:
        return json.loads(path.read_text())["key"] == key
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _payload(spec: SweepSpec, point: dict, shas: dict) -> dict:
    return {"analysis": spec.analysis, "options": spec.options, "point": point,
            "joint_map": spec.joint_map, "joint_sha": shas.get(point["joint"]),
            "vehicle_sha": shas.get(spec.vehicle_fmu), "joint_fmu": point["joint"],
            "vehicle_fmu": spec.vehicle_fmu}


def run_sweep(spec: SweepSpec, out_dir, engine: Engine = Engine(), progress=None) -> dict:
    """Run every point not yet in ``out_dir/points``; return counts (done, skipped, failed)."""
    out = ensure_dir(out_dir)
    ensure_dir(out / "points")
    todo, shas = _pending(spec, out, engine.fresh)
    counts = {"points": len(spec.points), "skipped": len(spec.points) - len(todo), "computed": 0,
              "failed": 0}
    try:
        if todo:
            _run(spec, out, engine, todo, shas, counts, progress)
    finally:                     # also after Ctrl-C: the results of every finished point
        write_results(spec, out)
    return counts


def _run(spec, out, engine, todo, shas, counts, progress) -> None:
    from distributed import as_completed
    client, cluster = _client(engine)
    try:
        blobs = {}
        if spec.analysis != "noop":
            blobs = client.scatter({sha: Path(p).read_bytes() for p, sha in shas.items()},
                                   broadcast=True)
        futures = {}
        for key, point in todo:
            payload = _payload(spec, point, shas)
            fut = client.submit(run_point, payload, blobs.get(payload["joint_sha"]),
                                blobs.get(payload["vehicle_sha"]) if spec.analysis == "gust"
                                else None, engine.point_timeout_s, key=f"point-{key}", pure=False)
            futures[fut] = (key, point)
        for done, fut in enumerate(as_completed(futures), 1):
            key, point = futures[fut]
            try:
                res = fut.result()
            except Exception as exc:            # KilledWorker: the FMU took its process down
                res = {"status": "failed", "error": f"the worker process died ({type(exc).__name__}"
                       "): an FMU crashed it"}
            counts["computed"] += 1
            counts["failed"] += res.get("status") != "ok"
            record = {"key": key, "point": point, **res}
            atomic_write_text(out / "points" / f"{key}.json", json.dumps(record, default=str) + "\n")
            if progress:
                progress(done, len(futures))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
