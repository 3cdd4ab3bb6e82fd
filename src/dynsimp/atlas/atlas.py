"""Running the atlas on Dask distributed: one architecture per task, results stored as they come.

:func:`run_atlas` enumerates the space (:mod:`dynsimp.atlas.space`), skips what the database
already holds when resuming, and submits one :func:`~dynsimp.atlas.task.run_task` per
architecture to a Dask cluster: a ``LocalCluster`` of ``workers`` processes with one thread
each by default, or the scheduler at ``scheduler`` (``tcp://host:8786``). The client writes each
task's rows into the database as its future completes (``as_completed``), so an interrupted run
loses only the tasks in flight. A task that raises is recorded in ``failures`` with its error,
and the run goes on; a worker that dies is replaced by the cluster and its task run again (Dask
gives up on a task that killed three workers, which is then a failure).

Example:
    >>> import tempfile, pathlib
    >>> from dynsimp.atlas.task import Settings
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "a.duckdb"
    >>> quick = Settings(goals=("decoupled",), freedoms=("redistribute",), configurations=300)
    >>> summary = run_atlas(1, quick, out, joints="R", workers=1, local=False, progress=False)
    >>> summary["computed"], summary["failed"]
    (2, 0)
"""

from __future__ import annotations

import datetime as _dt
import json
import logging
import os
import time
import uuid
from pathlib import Path

from .space import enumerate_space
from .store import Store
from .task import Settings, run_task

__all__ = ["run_atlas"]


def _now() -> _dt.datetime:
    return _dt.datetime.now(_dt.UTC).replace(tzinfo=None)


class _Lines:
    """Progress for a log (stderr not a terminal): one line per finished task, written after
    the task's rows are committed."""

    def __init__(self, enabled: bool) -> None:
        self.enabled, self.total, self.done, self.start = enabled, 0, 0, time.perf_counter()

    def __enter__(self) -> _Lines:
        return self

    def __exit__(self, *exc) -> None:
        pass

    def add_task(self, _name: str, total: int) -> int:
        self.total = total
        return 0

    def advance(self, _task: int) -> None:
        import sys

        self.done += 1
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        sys.stderr.write(f"atlas: {self.done}/{self.total} done, {rate:.3g} tasks/s, ETA {eta:.0f} s\n")
        sys.stderr.flush()


def _progress(enabled: bool, total: int):
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    class Rate(ProgressColumn):
        def render(self, task) -> Text:
            speed = task.finished_speed or task.speed
            return Text("? tasks/s" if speed is None else f"{speed:.2f} tasks/s")

    console = Console(stderr=True)
    if not console.is_terminal:
        return _Lines(enabled)
    return Progress(
        TextColumn("atlas"),
        BarColumn(),
        MofNCompleteColumn(),
        Rate(),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        disable=not enabled,
        transient=False,
    )


def run_atlas(
    dof: int,
    settings: Settings,
    out,
    *,
    joints: str = "RP",
    resume: bool = False,
    force: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    local: bool = True,
    window: int | None = None,
) -> dict:
    """Compute the atlas of ``dof`` joints into the DuckDB file ``out``; returns a summary.

    ``out`` must not exist unless ``resume`` (continue it: same settings, only what is missing)
    or ``force`` (replace it). ``local=False`` runs the tasks in this process instead of a
    cluster (for small atlases and doctests). ``window`` bounds the tasks in flight (default
    ``50 x`` the workers), so a 4-joint space does not sit in the scheduler at once.
    """
    out = Path(out)
    if not out.parent.is_dir():
        raise FileNotFoundError(f"{out.parent}: no such directory for --out")
    if out.exists() and not (resume or force):
        raise FileExistsError(f"{out} exists; pass --resume to continue it or --force to replace it")
    if force and not resume:
        for path in (out, out.with_name(out.name + ".wal")):
            if path.exists():
                path.unlink()
    space = enumerate_space(dof, max(1, len(settings.lengths)), joints)
    wanted = json.loads(settings.to_json())
    started = time.perf_counter()
    with Store(out) as store:
        stored = store.settings()
        if stored is not None and stored != wanted:
            raise ValueError(f"{out} was computed with other settings ({json.dumps(stored)}); use another --out")
        previous = store.con.execute("SELECT DISTINCT dof, joints FROM runs").fetchall()
        if previous and previous != [(dof, joints)]:
            raise ValueError(f"{out} holds an atlas of {previous[0][0]} joints ({previous[0][1]}); use another --out")
        done = store.done()
        todo = [a.code for a in space.canonical if a.code not in done]
        run_id = uuid.uuid4().hex[:12]
        workers = workers or os.cpu_count() or 1
        run_row = {
            "run_id": run_id,
            "started": _now(),
            "settings": settings.to_json(),
            "dof": dof,
            "joints": joints,
            "total": space.total,
            "normalized": space.normalized,
            "canonical": len(space.canonical),
            "workers": None if scheduler else workers,
            "scheduler": scheduler or ("local cluster" if local else "in process"),
            "tasks_done": 0,
            "tasks_failed": 0,
        }
        store.write_run(run_row)
        computed = failed = 0

        def record(code: str, output: dict | None, error: BaseException | None) -> None:
            nonlocal computed, failed
            if error is None:
                store.write_task(output, space.members[code])
                computed += 1
                failed += bool(output["failures"])
            else:
                failed += 1
                store.write_failure(
                    {
                        "code": code,
                        "goal": None,
                        "freedom": None,
                        "error": f"{type(error).__name__}: {error}",
                        "trace": "",
                        "run_id": run_id,
                    }
                )

        try:
            with _progress(progress, len(todo)) as bar:
                task = bar.add_task("atlas", total=len(todo))
                if not local:
                    for code in todo:
                        try:
                            output, error = run_task(code, settings, run_id), None
                        except Exception as exc:
                            output, error = None, exc
                        record(code, output, error)
                        bar.advance(task)
                else:
                    _run_on_dask(todo, settings, run_id, workers, scheduler, window, record, lambda: bar.advance(task))
        finally:
            run_row.update(
                finished=_now(),
                tasks_done=computed,
                tasks_failed=failed,
                seconds=time.perf_counter() - started,
            )
            store.write_run(run_row)
    return {
        "out": str(out),
        "run_id": run_id,
        "total": space.total,
        "normalized": space.normalized,
        "canonical": len(space.canonical),
        "already": len(done),
        "computed": computed,
        "failed": failed,
        "seconds": run_row["seconds"],
    }


def _run_on_dask(todo, settings, run_id, workers, scheduler, window, record, advance) -> None:
    from distributed import Client, LocalCluster, as_completed

    # the linear algebra is on small matrices, where BLAS threads only cost (workers inherit it)
    for name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        client = Client(cluster)
    try:
        window = window or 50 * max(1, workers)
        pending = iter(todo)
        codes = {}

        def submit(code: str):
            future = client.submit(run_task, code, settings, run_id, key=f"atlas-{run_id}-{code.replace(' ', '_')}")
            codes[future.key] = code
            return future

        first = [submit(code) for _, code in zip(range(window), pending, strict=False)]
        stream = as_completed(first, with_results=False)
        for future in stream:
            code = codes.pop(future.key)
            try:
                output, error = future.result(), None
            except Exception as exc:  # the task raised, or killed too many workers
                output, error = None, exc
            record(code, output, error)
            future.release()
            advance()
            nxt = next(pending, None)
            if nxt is not None:
                stream.add(submit(nxt))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
