"""The task engine of sweeps and comparisons: keyed tasks, one atomic result file each.

A task is a JSON payload (``payload["analysis"]`` names what :func:`.point.evaluate`
runs) with a key that hashes everything its result depends on. Its result is the atomic
file ``points/<key>.json``; a rerun skips every task with a valid file (and the files its
record lists under ``"files"``) and computes the rest. Tasks run on local workers forked from
this process (:mod:`.forkpool`) or on a Dask cluster by address. FMUs travel to remote
workers by content (scattered once, written to a sha256-named file in the worker's temp
folder); local runs keep the paths. A task that fails, whose worker dies (a crashing FMU) or that
runs past ``point_timeout_s`` (then each task runs in a child process on its worker) is
recorded ``failed`` with the reason; the others go on.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from .._version import __version__
from ..master import SandboxSettings, atomic_write_text, ensure_dir, json_text, running
from .case import Case
from .point import evaluate
from .scheduler import connect_scheduler


@dataclass(frozen=True)
class Engine:
    """Where tasks run: ``workers`` local processes, or the cluster at ``scheduler``.

    ``isolate``: every task in its own child process (FMUs that allow one instance per
    process); implied by ``point_timeout_s``. ``fresh``: recompute every task.
    """

    workers: int | None = None
    scheduler: str | None = None
    point_timeout_s: float | None = None
    fresh: bool = False
    isolate: bool = False
    #: how long to try to reach ``scheduler`` before giving up (--scheduler-timeout) [s]
    scheduler_timeout_s: float = 10.0
    #: the sandbox of every case's process (--sandbox; it changes no result, so it is not
    #: part of a task's key)
    sandbox: SandboxSettings = SandboxSettings()


@dataclass(frozen=True)
class Task:
    """One unit of work: its key and its case (:class:`cosim.studies.case.Case`).

    The FMUs with a sha256 in the case go to a cluster's workers by content and reach
    :func:`.point.evaluate` at their copies' paths (:meth:`Case.resolved`); local workers
    use the paths as they are (a shared filesystem).
    """

    key: str
    payload: "Case"

    @property
    def fmus(self) -> dict:
        """path -> sha256 of the FMUs to ship."""
        return self.payload.shipped()


def task_key(identity: dict) -> str:
    """A result's identity: ``identity`` (FMUs by sha256) and the buscosim version, hashed."""
    text = json.dumps(dict(identity, version=__version__), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def read_record(points_dir: Path, key: str) -> dict | None:
    """The stored result of task ``key``, or None if missing, corrupt or incomplete."""
    try:
        rec = json.loads((Path(points_dir) / f"{key}.json").read_text())
        if rec["key"] != key:
            return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not all(Path(f).is_file() for f in rec.get("files", ())):
        return None
    return rec


def _materialize(sha: str, blob: bytes, scratch: str) -> str:
    """The FMU ``blob`` as a file on this worker (written once per content and run), in the
    run's folder ``scratch`` of the worker's temp folder (removed at the run's end)."""
    folder = Path(tempfile.gettempdir()) / scratch
    folder.mkdir(exist_ok=True)
    path = folder / f"{sha}.fmu"
    if not path.is_file() or path.stat().st_size != len(blob):
        tmp = folder / f".{sha}.{os.getpid()}.tmp"
        tmp.write_bytes(blob)
        os.replace(tmp, path)
    return str(path)


def run_point(case, blobs: dict, timeout_s: float | None, isolate: bool,
              scratch: str = "") -> dict:
    """A task on a worker: the FMUs shipped with it materialized, its case run (isolated if
    asked or timed). ``case``: a :class:`~cosim.studies.case.Case`."""
    if blobs:
        case = case.resolved({sha: _materialize(sha, blob, scratch)
                              for sha, blob in blobs.items()})
    if timeout_s is None and not isolate:
        from .point import needs_fork, run_forked
        return run_forked(case) if needs_fork(case) else evaluate(case)
    return _run_isolated(case, timeout_s)


def _remove_scratch(scratch: str) -> None:
    """On a worker at the run's end: its shipped FMUs."""
    import shutil
    shutil.rmtree(Path(tempfile.gettempdir()) / scratch, ignore_errors=True)


def _scratch_root() -> Path:
    """This run's temporary folder (Dask's worker space, shipped FMUs of local workers); the
    folders of runs whose driver was killed are removed first."""
    import shutil
    for old in Path(tempfile.gettempdir()).glob("buscosim_sweep_*_*"):
        pid = old.name.split("_")[2]
        if pid.isdigit() and not running(int(pid)):        # (a zombie has ended)
            shutil.rmtree(old, ignore_errors=True)
    return Path(tempfile.mkdtemp(prefix=f"buscosim_sweep_{os.getpid()}_"))


def _run_isolated(case, timeout_s: float | None) -> dict:
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "cosim.studies.point"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        stdout, stderr = proc.communicate(json.dumps(case.as_dict()), timeout=timeout_s)
    except subprocess.TimeoutExpired:
        from ..master import group_members, remove_extractions
        members = set(group_members(proc.pid)) | {proc.pid}
        os.killpg(proc.pid, signal.SIGKILL)          # the point and its FMU workers
        proc.communicate()
        for pid in members:        # what they extracted (they cannot remove it themselves)
            remove_extractions(pid)
        return {"status": "failed", "error": f"timed out after {timeout_s:g} s (--point-timeout)",
                "wall_s": time.perf_counter() - t0}
    if proc.returncode != 0 or not stdout.strip():
        rc = proc.returncode
        how = f"signal {-rc}" if rc < 0 else f"exit code {rc}"
        return {"status": "failed", "error": f"the point's process crashed ({how}): "
                f"{stderr.strip()[-300:]}", "wall_s": time.perf_counter() - t0}
    return json.loads(stdout)


def _remove_stale_temp_files(points: Path, age_s: float = 60.0) -> None:
    """Temp files of point writes cut short (a driver killed while it wrote one)."""
    now = time.time()
    for p in points.glob(".*.json.*"):
        try:
            if now - p.stat().st_mtime > age_s:
                p.unlink()
        except OSError:
            pass


def run_tasks(tasks: list, points_dir, engine: Engine = Engine(), progress=None,
              pool: "Pool | None" = None) -> dict:
    """Run every task without a valid result in ``points_dir``; return the counts.

    ``progress(done, total, failed)`` after each computed task. Counts: ``points`` (all tasks),
    ``skipped`` (valid results found), ``computed``, ``failed``. ``pool``: an open
    :class:`Pool` to run on (an optimizer's rounds share one cluster); else one for this call.
    """
    points = ensure_dir(points_dir)
    _remove_stale_temp_files(points)
    todo, keys = [], set()
    for task in tasks:
        if engine.fresh:
            (points / f"{task.key}.json").unlink(missing_ok=True)
        if task.key not in keys and read_record(points, task.key) is None:
            todo.append(task)
        keys.add(task.key)
    counts = {"points": len(tasks), "skipped": len(tasks) - len(todo), "computed": 0, "failed": 0}
    if todo and pool is None:
        with Pool(engine) as own:
            _run(todo, points, own, counts, progress)
    elif todo:
        _run(todo, points, pool, counts, progress)
    return counts


class Pool:
    """The workers of one run, kept for several rounds of tasks: started by the first round
    with work to do, ended by :meth:`close` or at the end of a ``with`` block. Local workers
    are forked from this process (:mod:`.forkpool`); a cluster by address is Dask's (this
    run's files on every worker removed at the end)."""

    def __init__(self, engine: Engine = Engine()):
        self.engine = engine
        self._open = None            # Dask: (client, scratch) once started
        self._local = None           # local: the ForkPool once started
        self._shipped: dict = {}     # sha256 -> the scattered FMU's future

    def __enter__(self) -> "Pool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def results(self, todo):
        """Run the tasks ``todo``: ``(task, result)`` as each finishes (a task whose worker
        died is a failed result naming it)."""
        if self.engine.scheduler:
            yield from self._cluster_results(todo)
            return
        if self._local is None:
            from .forkpool import ForkPool
            self._local = ForkPool(self._local_point, self.engine.workers or os.cpu_count()
                                   or 1)
        for task, (kind, value) in self._local.run(todo):
            yield task, value if kind == "ok" else {"status": "failed", "error": value}

    def _local_point(self, task: "Task") -> dict:
        """A task on a local worker: the FMUs at their paths (this machine's files)."""
        case = dataclasses.replace(task.payload, sandbox=dataclasses.asdict(self.engine.sandbox))
        return run_point(case, {}, self.engine.point_timeout_s, self.engine.isolate)

    def _cluster_results(self, todo):
        from distributed import as_completed
        futures: dict = {}
        try:
            futures = self._submit(todo)
            for fut in as_completed(futures):
                try:
                    res = fut.result()
                except Exception as exc:        # KilledWorker: the FMU took its process down
                    res = {"status": "failed", "error": f"the worker process died "
                           f"({type(exc).__name__}): an FMU crashed it"}
                yield futures[fut], res
        except BaseException:            # Ctrl-C: this run's tasks end, the cluster stays up
            try:
                self._open[0].cancel(list(futures))
            except Exception:
                pass
            raise

    def _submit(self, todo) -> dict:
        """Submit the tasks ``todo`` to the cluster; the futures -> task."""
        if self._open is None:
            scratch = _scratch_root()
            client = connect_scheduler(self.engine.scheduler,
                                       self.engine.scheduler_timeout_s)
            self._open = (client, scratch)
        client, scratch = self._open
        fmus = {sha: p for t in todo for p, sha in t.fmus.items() if sha not in self._shipped}
        if fmus:                     # workers need not share our filesystem: FMUs by content
            self._shipped |= client.scatter({sha: Path(p).read_bytes() for sha, p in fmus.items()},
                                            broadcast=True)
        futures = {}
        for task in todo:
            blobs = {sha: self._shipped[sha] for sha in task.fmus.values() if sha in self._shipped}
            case = dataclasses.replace(task.payload, sandbox=dataclasses.asdict(self.engine.sandbox))
            fut = client.submit(run_point, case, blobs, self.engine.point_timeout_s,
                                self.engine.isolate, scratch.name + "_fmus",
                                key=f"point-{task.key}", pure=False)
            futures[fut] = task
        return futures

    def close(self) -> None:
        if self._local is not None:
            local, self._local = self._local, None
            local.close()
        if self._open is not None:
            opened, self._open = self._open, None
            _close(*opened)


def _run(todo, points: Path, pool: Pool, counts: dict, progress) -> None:
    for done, (task, res) in enumerate(pool.results(todo), 1):
        res = _write_files(res, points.parent)
        counts["computed"] += 1
        counts["failed"] += res.get("status") != "ok"
        record = {"key": task.key, **res}
        atomic_write_text(points / f"{task.key}.json", json_text(record) + "\n")
        if progress:
            progress(done, len(todo), counts["failed"])


def pack_file(path) -> str:
    """A result file's bytes for the trip back through Dask (zlib, base64 text in JSON)."""
    import base64
    import zlib
    return base64.b64encode(zlib.compress(Path(path).read_bytes(), 6)).decode("ascii")


def _write_files(res: dict, root: Path) -> dict:
    """Write the files a task sent back (``files_out``: name relative to the study's folder ->
    :func:`pack_file` text) where the driver keeps them; list them in ``files``."""
    import base64
    import zlib
    if not res.get("files_out"):
        return res
    from ..master import atomic_path
    res = dict(res)
    written = []
    for name, text in res.pop("files_out").items():
        target = (root / name).resolve()
        if root.resolve() not in target.parents:    # a task names files inside the folder only
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(target) as tmp:
            Path(tmp).write_bytes(zlib.decompress(base64.b64decode(text)))
        written.append(str(target))
    res["files"] = list(res.get("files", ())) + written
    return res


def _close(client, scratch: Path) -> None:
    """End the run's use of the cluster and remove what it made on every worker."""
    import shutil
    try:
        client.run(_remove_scratch, scratch.name + "_fmus", wait=True)
    except Exception:        # a worker gone or a cluster shutting down: best effort
        pass
    client.close()
    shutil.rmtree(scratch, ignore_errors=True)
    _remove_scratch(scratch.name + "_fmus")
