"""Bake many characters: local worker processes, or a dask.distributed cluster.

One task per character; inside a task the runner bakes that character's passes
in dependency order. A failing character is recorded (status ``failed`` with
its one-line error) and never stops the others.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from skinbake.errors import ParameterError, SkinbakeError, UsageError, located
from skinbake.pipeline.config import CONFIG_NAME


def find_characters(root: Path) -> list[Path]:
    """Every folder under ``root`` holding a ``skinbake.toml``, sorted (``root`` itself included)."""
    root = Path(root)
    if not root.is_dir():
        raise ParameterError(f"{root}: not a folder")
    found = sorted({p.parent for p in root.rglob(CONFIG_NAME) if ".skinbake" not in p.parts})
    return found


def bake_character(character: str, out_dir: str, force: bool = False, report: bool = True,
                   depfile: str | None = None) -> dict[str, Any]:
    """Bake one character and return a JSON-able result (never raises for a user error).

    Picklable top-level function: this is the unit of work sent to a process
    pool or a dask worker. Bakes in one process run one at a time (:data:`_BAKE_LOCK`): a dask
    worker with several threads runs several tasks at once, and two bakes in threads of one
    process broke (pymeshlab's subdivision failed with ``std::bad_alloc`` in both, and the image
    readers' stderr redirection left the process's stderr on /dev/null; Dec 25 2026). A bake uses
    every core anyway. ``queued_seconds`` in the result: the wait for another bake of the process.
    """
    from skinbake.runtime import memory_state, release_free_memory

    t0 = time.perf_counter()
    result: dict[str, Any] = {"character": str(character), "output_dir": str(out_dir)}
    with _BAKE_LOCK:
        result["queued_seconds"] = round(time.perf_counter() - t0, 3)
        result["started_at"] = round(time.time(), 3)
        _bake_one(result, character, out_dir, force, report, depfile)
        # an idle worker holds its base, not the bake's freed peak (the scanned head's blur stack at
        # 4096^2: 3.00 -> 0.59 GiB resident, in 0.31 s), which the batch's memory admission counts on
        release_free_memory()
        result["finished_at"] = round(time.time(), 3)
    result["seconds"] = round(time.perf_counter() - t0, 3)
    result["host"] = os.uname().nodename
    result["memory"] = memory_state()["mode"]  # tuned in skinbake's own workers; a dask worker's is its own
    return result


#: One bake at a time per process (:func:`bake_character`).
_BAKE_LOCK = threading.Lock()


def _bake_one(result: dict[str, Any], character: str, out_dir: str, force: bool, report: bool,
              depfile: str | None) -> None:
    """:func:`bake_character`'s bake, its report and depfile, into ``result``."""
    from skinbake.pipeline.runner import bake, write_depfile

    report_notes: list[str] = []
    try:
        def finish(res) -> None:  # (with the output folder still locked)
            if report:
                from skinbake.report import build_report_if_stale

                build_report_if_stale(res.out_dir, on_note=report_notes.append)
            if depfile:
                write_depfile(Path(depfile), res.out_dir / "manifest.json", res.inputs_read)

        res = bake(Path(character), Path(out_dir), force=force, echo=lambda line: None, progress=False, after=finish)
        summary = res.summary()
        result.update(status="ok", name=summary["character"], baked=summary["baked"], cached=summary["cached"],
                      outputs=[o["path"] for o in summary["outputs"]],
                      warnings=summary["warnings"] + [{"pass": "report", "message": n} for n in report_notes])
    except SkinbakeError as exc:
        result.update(status="failed", error=str(exc), exit_status=exc.exit_code, **located(exc))
    except Exception as exc:  # noqa: BLE001 - a bug in one character must not stop the batch
        result.update(status="failed", error=f"internal error: {type(exc).__name__}: {exc}", exit_status=3)


def _jobs(root: Path, out_root: Path) -> tuple[list[tuple[str, str]], list[dict[str, Any]]]:
    """(character, output folder) per character under ``root``, and a failed result for each
    character whose output folder another one's is too (``root`` holding a character and a
    sub-folder of the same name: the bakes would take turns replacing each other's outputs)."""
    chars = find_characters(root)
    if not chars:
        raise ParameterError(f"{root}: no character folders (no {CONFIG_NAME} found below it)")
    by_out: dict[Path, list[Path]] = {}
    for c in chars:
        rel = c.relative_to(root) if c != root else Path(c.name)
        by_out.setdefault(Path(out_root) / rel, []).append(c)
    jobs, clashes = [], []
    for out, cs in by_out.items():
        if len(cs) == 1:
            jobs.append((str(cs[0]), str(out)))
            continue
        for c in cs:
            others = ", ".join(str(o) for o in cs if o != c)
            clashes.append({"character": str(c), "output_dir": str(out), "status": "failed", "seconds": None,
                            "exit_status": 1,
                            "error": f"{c}: its output folder {out} is also that of {others}; rename one of "
                                     "the folders (or bake them separately)"})
    return jobs, clashes


class _Results:
    """The results of a batch as they arrive, each passed to ``on_result`` (streamed progress)."""

    def __init__(self, on_result: Callable[[dict[str, Any]], None] | None, first: list[dict[str, Any]]):
        self.on_result, self.items = on_result, []
        for r in first:
            self.add(r)

    def add(self, r: dict[str, Any]) -> None:
        self.items.append(r)
        if self.on_result:
            self.on_result(r)

    def sorted(self) -> list[dict[str, Any]]:
        return sorted(self.items, key=lambda r: r["character"])


def _failed(character: str, out_dir: str, exc: BaseException, where: str) -> dict[str, Any]:
    return {"character": character, "output_dir": out_dir, "status": "failed", "seconds": None,
            "error": f"{where}: {type(exc).__name__}: {exc}", "exit_status": 3}


class MemoryAdmission:
    """Which bakes of a local batch may run together: the sum of the running bakes' estimated peaks
    (:func:`skinbake.pipeline.memory.character_peak_bytes`), the new one's, and each idle worker's
    base (:data:`~skinbake.pipeline.memory.BASE_BYTES`: a worker gives a bake's freed memory back when
    it ends, :func:`bake_character`) must fit in ``budget`` bytes (the memory available when the batch
    started). A bake admitted alone always runs: too big for the machine, its own memory check fails it
    with the reason. ``budget`` None: no limit but the worker count.
    """

    def __init__(self, budget: int | None, workers: int):
        self.budget, self.workers = budget, workers
        self.running: dict[Any, int] = {}

    def full(self) -> bool:
        """Every worker has a bake."""
        return len(self.running) >= self.workers

    def admits(self, estimate: int) -> bool:
        from skinbake.pipeline.memory import BASE_BYTES

        if self.full():
            return False
        if self.budget is None or not self.running:
            return True
        idle = self.workers - len(self.running) - 1
        return sum(self.running.values()) + estimate + idle * BASE_BYTES <= self.budget

    def start(self, key: Any, estimate: int) -> None:
        self.running[key] = estimate

    def finish(self, key: Any) -> None:
        del self.running[key]


def run_local(root: Path, out_root: Path, *, workers: int | None = None, force: bool = False,
              on_result: Callable[[dict[str, Any]], None] | None = None,
              memory_budget: int | None = None) -> list[dict[str, Any]]:
    """Bake every character under ``root`` in parallel worker processes (each tuned by
    :func:`skinbake.runtime.tune_memory`), as many at once as :class:`MemoryAdmission` lets fit in
    ``memory_budget`` bytes (default: the memory available now; no limit with
    ``SKINBAKE_MEMORY_CHECK=off``). Each result gains ``estimated_peak_gib`` and
    ``memory_wait_seconds`` (how long it waited for memory with a worker free)."""
    from skinbake.runtime import memory_mode

    memory_mode(os.environ)  # a bad SKINBAKE_MEMORY is one clear error here, not a broken pool
    jobs, clashes = _jobs(root, out_root)
    results = _Results(on_result, clashes)
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    estimates, add = _estimates(jobs, results)
    if workers == 1:
        for c, o in jobs:
            add(bake_character(c, o, force))
        return results.sorted()
    # "spawn", not fork: forking a process whose numba/OpenMP worker threads hold
    # locks can deadlock the child (seen when a batch runs after a bake in-process).
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, wait

    from skinbake.runtime import tune_memory

    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=tune_memory) as pool:
        _run_admitted(jobs, estimates, MemoryAdmission(_local_budget(memory_budget), workers),
                      lambda c, o: pool.submit(bake_character, c, o, force),
                      lambda fs: wait(fs, return_when=FIRST_COMPLETED)[0], add, "worker process failed")
    return results.sorted()


def _estimates(jobs: list[tuple[str, str]], results: _Results) -> tuple[dict[str, int], Callable[..., None]]:
    """Each job's estimated peak (bytes), and the function adding a result with its memory fields."""
    from skinbake.pipeline import memory

    estimates = {c: memory.character_peak_bytes(Path(c)) for c, _ in jobs}

    def add(r: dict[str, Any], waited: float = 0.0) -> None:
        r["estimated_peak_gib"] = round(estimates[r["character"]] / memory.GIB, 2)
        r["memory_wait_seconds"] = round(waited, 3)
        results.add(r)

    return estimates, add


def _local_budget(memory_budget: int | None) -> int | None:
    """The memory bakes on this machine may take together: ``memory_budget``, else what is available
    now (None, no limit, with ``SKINBAKE_MEMORY_CHECK=off`` or where it is not known)."""
    from skinbake.pipeline import memory

    if memory_budget is None and not memory.check_disabled():
        memory_budget = memory.available_bytes()
    return memory_budget


def _run_admitted(jobs: list[tuple[str, str]], estimates: dict[str, int], admission: MemoryAdmission,
                  submit: Callable[[str, str], Any], wait_first: Callable[[list], Any],
                  add: Callable[..., None], where: str) -> None:
    """Submit ``jobs`` in order as ``admission`` lets them start (a smaller bake behind a held one may
    start first), and ``add`` each result as it ends, with how long it waited for memory with a
    worker free; a submission or task that raises fails its character (``where``: by what)."""
    pending = list(jobs)
    held_since: dict[str, float] = {}  # character -> when it first waited for memory with a worker free
    waited: dict[str, float] = {}  # character -> how long it waited (s)
    running: dict[Any, tuple[str, str]] = {}
    while pending or running:
        for job in list(pending):
            c, o = job
            if admission.full():
                break
            if not admission.admits(estimates[c]):
                held_since.setdefault(c, time.perf_counter())
                continue
            pending.remove(job)
            waited[c] = time.perf_counter() - held_since[c] if c in held_since else 0.0
            try:
                fut = submit(c, o)
            except Exception as exc:  # noqa: BLE001 - the pool broke (a killed worker): the rest fail too
                add(_failed(c, o, exc, where), waited[c])
                continue
            running[fut] = job
            admission.start(fut, estimates[c])
        if not running:
            continue
        for fut in wait_first(list(running)):
            c, o = running.pop(fut)
            admission.finish(fut)
            try:
                r = fut.result()
            except Exception as exc:  # noqa: BLE001 - a worker killed (BrokenProcessPool, a dead dask worker)
                r = _failed(c, o, exc, where)
            add(r, waited[c])


def run_dask(root: Path, out_root: Path, scheduler: str, *, force: bool = False,
             on_result: Callable[[dict[str, Any]], None] | None = None,
             memory_budget: int | None = None) -> list[dict[str, Any]]:
    """Submit one task per character to the dask.distributed scheduler at ``scheduler``.

    ``scheduler="local"`` starts a LocalCluster on this machine for the batch, its workers without
    dask's per-worker memory limit (the machine's memory divided by the workers: with two 8192^2 heads
    its nanny restarted the workers at 95 % of 11.8 GiB on every retry; one bake failed, the other was
    still restarting after 3 minutes) and
    its tasks submitted as :class:`MemoryAdmission` lets them fit in ``memory_budget`` (as
    :func:`run_local`). On another cluster, a character whose estimated peak is over every worker's
    dask memory limit (times its ``terminate`` fraction) fails at once, naming the limit.
    Results stream back as tasks finish; a worker that dies fails only its task.
    """
    import dask
    from distributed import Client, LocalCluster, wait

    jobs, clashes = _jobs(root, out_root)
    results = _Results(on_result, clashes)
    if not jobs:
        return results.sorted()
    estimates, add = _estimates(jobs, results)
    cluster = None
    saved_env = dict(os.environ)  # (a dask Nanny sets its pre-spawn environment in this process's too)
    try:
        if scheduler == "local":
            n = min(len(jobs), os.cpu_count() or 1)
            from skinbake.runtime import memory_mode, worker_environment

            memory_mode(os.environ)  # a bad SKINBAKE_MEMORY is one clear error here
            # glibc reads its variables when the process starts: a Nanny's ``env`` is set in the worker
            # after that (it left the worker with dask's MALLOC_TRIM_THRESHOLD_=65536 and mapping every
            # large array afresh), its pre-spawn environment before
            spawn_env = {f"distributed.nanny.pre-spawn-environ.{k}": v
                         for k, v in worker_environment(os.environ).items()}
            with dask.config.set(spawn_env):
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                       memory_limit=0)
            client = Client(cluster)
            admission = MemoryAdmission(_local_budget(memory_budget), n)
        else:
            _check_address(scheduler)
            try:
                client = Client(scheduler, timeout=30)
            except (OSError, TimeoutError) as exc:
                raise ParameterError(f"cannot reach dask scheduler {scheduler!r}: {exc}") from None
            admission = MemoryAdmission(None, len(jobs))
        with client:
            if scheduler != "local":
                jobs = _fitting_workers(client, scheduler, jobs, estimates, add)
            if jobs:
                # (on every worker's main thread, before its tasks; the local cluster's workers are ours to tune)
                client.register_plugin(_worker_plugin(tune=scheduler == "local"))
            keys = {c: f"skinbake-{i}-{Path(c).name}" for i, (c, _) in enumerate(jobs)}
            _run_admitted(jobs, estimates, admission,
                          lambda c, o: client.submit(bake_character, c, o, force, key=keys[c], pure=False),
                          lambda fs: wait(fs, return_when="FIRST_COMPLETED").done, add,
                          "task failed on the cluster")
        return results.sorted()
    finally:
        if cluster is not None:
            cluster.close()
        for k in set(os.environ) - set(saved_env):
            del os.environ[k]
        os.environ.update(saved_env)


def _fitting_workers(client, scheduler: str, jobs: list[tuple[str, str]], estimates: dict[str, int],
                     add: Callable[..., None]) -> list[tuple[str, str]]:
    """The jobs some worker of the cluster can hold; each other one is added as failed (its estimated
    peak over every worker's dask memory limit times ``distributed.worker.memory.terminate``, where
    the nanny restarts the worker and the task is retried). Workers without a limit hold any."""
    import dask

    from skinbake.pipeline import memory

    limits = [w.get("memory_limit") or 0 for w in client.scheduler_info().get("workers", {}).values()]
    if not limits or any(lim <= 0 for lim in limits):
        return jobs
    frac = dask.config.get("distributed.worker.memory.terminate", 0.95) or 1.0
    room = max(limits) * float(frac)
    keep = []
    for c, o in jobs:
        if estimates[c] <= room:
            keep.append((c, o))
            continue
        add({"character": c, "output_dir": o, "status": "failed", "seconds": None, "exit_status": 1,
             "key": "output.resolution", "file": str(Path(c) / CONFIG_NAME),
             "error": f"{c}: its bake needs about {estimates[c] / memory.GIB:.1f} GiB and the largest worker of "
                      f"{scheduler} may take {room / memory.GIB:.1f} GiB (dask memory_limit "
                      f"{max(limits) / memory.GIB:.1f} GiB x terminate {frac:g}), past which its nanny restarts "
                      "it: start workers with a larger --memory-limit (or 0), or lower output.resolution"})
    return keep


def main_thread_setup() -> None:
    """What a process must do on its main thread before a bake runs in another thread: import pymeshlab
    and make one MeshSet. A dask worker runs its tasks in threads, and a process that first imported
    pymeshlab in a thread other than its main one, after numba or scipy, aborted at exit ("malloc_consolidate():
    unaligned fastbin chunk detected", SIGABRT) once a subdivision had run (pymeshlab 2025.7.post1; in a
    plain thread 3 runs of 3, none of 2 with this first; a dask LocalCluster worker printed the same at exit
    without it, nothing with it; Dec 25 2026). Without it, :mod:`skinbake.geometry.meshlab` refuses that
    first import off the main thread with this remedy."""
    from skinbake.geometry.meshlab import pymeshlab_module

    pymeshlab_module().MeshSet()


def _worker_plugin(tune: bool = False):
    """A dask WorkerPlugin running :func:`main_thread_setup` (a plugin's setup runs on the worker's main
    thread, its tasks in a thread pool), and with ``tune`` :func:`skinbake.runtime.tune_memory`."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class MainThreadSetup(WorkerPlugin):
        name = "skinbake-main-thread-setup"

        def setup(self, worker) -> None:
            main_thread_setup()
            if tune:
                from skinbake.runtime import tune_memory

                tune_memory()

    return MainThreadSetup()


def _check_address(scheduler: str) -> None:
    """A :class:`ParameterError` naming ``--scheduler`` unless it parses as a dask address (checked
    before ``Client``, whose own ValueError leaves its event loop half started)."""
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port

    try:
        scheme, location = parse_address(scheduler)
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except (ValueError, TypeError) as exc:  # 'notaurl', 'tcp://'
        raise UsageError(f"--scheduler {scheduler!r}: not a dask scheduler address "
                             f"(expected 'local' or e.g. tcp://host:8786): {exc}") from None


def summarise(results: list[dict[str, Any]]) -> dict[str, Any]:
    ok = sum(r["status"] == "ok" for r in results)
    return {"characters": len(results), "ok": ok, "failed": len(results) - ok, "results": results}


def iter_summary_lines(summary: dict[str, Any]) -> Iterator[str]:
    for r in summary["results"]:
        secs = "" if r.get("seconds") is None else f"{r['seconds']:7.2f} s"
        if r["status"] == "ok":
            what = f"baked {len(r['baked'])}, cached {len(r['cached'])}, {len(r['outputs'])} outputs"
        else:
            what = r["error"]
        yield f"{r['status']:6s} {secs}  {r['character']}: {what}"
    waited = [r for r in summary["results"] if r.get("memory_wait_seconds")]
    if waited:
        peaks = ", ".join(f"{r['estimated_peak_gib']:g}" for r in waited)
        total = sum(r["memory_wait_seconds"] for r in waited)
        yield f"memory: {len(waited)} bake(s) waited {total:.1f} s in all for memory to start (estimated peaks {peaks} GiB)"
    yield f"{summary['ok']} ok, {summary['failed']} failed, of {summary['characters']} character(s)"
