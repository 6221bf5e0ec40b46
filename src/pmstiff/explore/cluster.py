"""Where the tasks of a sweep run: in this process, on an embedded Dask cluster, or on an existing one.

``scheduler=None`` runs the tasks one after the other here; each task is a
compiled kernel call that already uses every core. ``"local"`` starts a
``distributed.LocalCluster`` on 127.0.0.1 (no dashboard) for the duration of
the call; ``"tcp://host:port"`` connects to a running ``dask scheduler``. The
tasks and their order of assembly do not depend on the scheduler, so the
results are bit-identical. A worker that dies mid-sweep costs only its running
tasks, which the scheduler runs again elsewhere; each result is taken once, by
its task index.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import uuid
from typing import Any, Callable, Iterator, Sequence

from tqdm import tqdm

from ..errors import InputError

_HINT = "pip install 'pmstiff[explore]'"
_UNGUARDED = ("a script that starts it must do so under `if __name__ == \"__main__\":` (each worker process "
              "imports the script, and would run it again)")


def check_scheduler(scheduler) -> None:
    """Raises InputError unless ``scheduler`` is None, ``"local"`` or a ``tcp://host:port`` address."""
    if scheduler is None or scheduler == "local":
        return
    if not (isinstance(scheduler, str) and scheduler.startswith(("tcp://", "tls://")) and ":" in scheduler[6:]):
        raise InputError(f"scheduler = {scheduler!r}: expected None (this process), 'local' "
                         "(an embedded Dask cluster) or an address 'tcp://host:port'")


def _distributed():
    try:
        import distributed  # deferred: dask (extra)
    except ImportError as exc:  # pragma: no cover - the explore extra is installed in CI
        raise ImportError(f"a Dask scheduler needs dask.distributed: {_HINT}") from exc
    return distributed


@contextlib.contextmanager
def client(scheduler: str, timeout: float = 30.0):
    """A ``distributed.Client`` for ``"local"`` (a LocalCluster on loopback, closed on exit)
    or a ``tcp://`` address (the cluster is left running)."""
    distributed = _distributed()
    if scheduler == "local":
        if getattr(multiprocessing.current_process(), "_inheriting", False):
            # a worker being started imports the parent's script, which would start a cluster again
            raise InputError(f"scheduler = 'local' while a worker process starts: {_UNGUARDED}")
        try:
            cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                               dashboard_address=None, silence_logs=40)
        except RuntimeError as exc:
            raise InputError(f"scheduler = 'local': the embedded Dask cluster did not start ({exc}); "
                             f"{_UNGUARDED}") from None
        with cluster, distributed.Client(cluster, timeout=timeout) as c:
            yield c
    else:
        try:
            c = distributed.Client(scheduler, timeout=timeout)
        except OSError as exc:
            raise InputError(f"scheduler = {scheduler!r}: no Dask scheduler answers there ({exc})") from None
        with c:
            yield c


def run(fn: Callable[..., Any], tasks: Sequence[tuple], scheduler=None,
        progress: bool = False, desc: str = "tasks") -> Iterator[tuple[int, Any]]:
    """Yield ``(index, fn(*tasks[index]))`` once per task, in completion order.

    Raises:
        InputError: bad scheduler, or no scheduler at the address.
    """
    check_scheduler(scheduler)
    bar = None
    if progress:
        bar = tqdm(total=len(tasks), desc=desc, unit="task")
    try:
        if scheduler is None:
            for i, args in enumerate(tasks):
                yield i, fn(*args)
                if bar is not None:
                    bar.update()
            return
        distributed = _distributed()
        with client(scheduler) as c:
            # One key per task (a task rerun after a worker loss keeps it), unique per call.
            token = uuid.uuid4().hex[:12]
            futures = {c.submit(fn, *args, key=f"pmstiff-{token}-{i}", pure=False, retries=3): i
                       for i, args in enumerate(tasks)}
            seen: set[int] = set()
            for fut in distributed.as_completed(futures):
                i = futures[fut]
                if i in seen:                       # never counted twice
                    continue
                seen.add(i)
                result = fut.result()
                fut.release()
                yield i, result
                if bar is not None:
                    bar.update()
            if len(seen) != len(tasks):  # pragma: no cover - as_completed yields every future
                raise RuntimeError(f"{len(tasks) - len(seen)} sweep tasks did not return")
    finally:
        if bar is not None:
            bar.close()
