"""Evaluate many candidates — optimiser populations, sweep variants — serially or on a Dask cluster.

One interface for both: ``Evaluator.map(fn, context, items)`` returns ``[fn(context, item) for item in
items]`` in order. ``scheduler="serial"`` runs that loop here; ``"local"`` starts a
``dask.distributed.LocalCluster`` of worker processes bound to 127.0.0.1 (no dashboard); any other value
is the address of an existing scheduler (``tcp://host:8786``), so a designer who outgrows one machine
points the same command at their cluster. Every item is evaluated on its own by the same pure function,
so the results do not depend on where, or in which chunk, an item ran: a fixed seed gives the same
optimisation serially and on any cluster (``tests/test_parallel.py``).

The shared ``context`` (a problem definition, a base design) is scattered to the workers once and reused
while the same object is passed again, so a generation of an optimiser ships only its parameter vectors.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
import os
from collections.abc import Callable, Sequence
from typing import Any, cast

log = logging.getLogger(__name__)

__all__ = ["LOCAL", "SERIAL", "Evaluator", "Interrupted", "check_scheduler_address", "default_workers"]

SERIAL = "serial"
LOCAL = "local"
#: Chunks per worker: enough to balance uneven items, few enough that task overhead stays small.
CHUNKS_PER_WORKER = 4


def default_workers() -> int:
    """Return the number of local worker processes to start: one per CPU core."""
    return max(1, os.cpu_count() or 1)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during ``Evaluator.map``: ``done`` holds the results finished by then, by item index."""

    def __init__(self, done: dict[int, Any]) -> None:
        super().__init__(f"interrupted with {len(done)} item(s) done")
        self.done = done


def check_scheduler_address(address: str) -> str:
    """Return ``address`` (``tcp://host:port``, ``host:port``, …) stripped, or raise ValueError in one line.

    Dask reads a bare ``host`` as ``tcp://host`` and then refuses it deep inside ``Client`` (no port);
    this says so before anything is started.
    """
    from distributed.comm.addressing import parse_address, parse_host_port

    text = address.strip()
    try:
        scheme, location = parse_address(text)
        if scheme in ("tcp", "tls", "ws", "wss"):
            parse_host_port(location)
    except (ValueError, TypeError) as err:
        raise ValueError(
            f"{address!r} is not a Dask scheduler address ({err}); give one such as tcp://host:8786"
        ) from None
    return text


def _run_chunk(fn: Callable[[Any, Any], Any], context: Any, items: Sequence[Any]) -> list[Any]:
    return [fn(context, item) for item in items]


def _run_serially(fn: Callable[[Any, Any], Any], context: Any, items: Sequence[Any]) -> list[Any]:
    """Return ``[fn(context, item) ...]``; on Ctrl-C raise Interrupted with the results done so far."""
    results: list[Any] = []
    try:
        for item in items:
            results.append(fn(context, item))  # noqa: PERF401 (a loop keeps what was done at a Ctrl-C)
    except KeyboardInterrupt:
        raise Interrupted(dict(enumerate(results))) from None
    return results


class Evaluator:
    """Run ``fn(context, item)`` over items in this process or on Dask workers; use as a context manager.

    Parameters
    ----------
    scheduler : str
        ``"serial"``, ``"local"`` (start a local cluster) or a Dask scheduler address.
    n_workers : int or None
        Worker processes for ``"local"``; None = one per core. Ignored otherwise.
    timeout_s : float
        How long to wait for an existing scheduler to answer and to have at least one worker.
    """

    def __init__(
        self, scheduler: str = LOCAL, *, n_workers: int | None = None, timeout_s: float = 30.0
    ) -> None:
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise ValueError(f"scheduler must be 'serial', 'local' or a scheduler address, got {scheduler!r}")
        if n_workers is not None and n_workers < 1:
            raise ValueError(f"n_workers must be at least 1, got {n_workers}")
        if scheduler.strip() not in (SERIAL, LOCAL):
            scheduler = check_scheduler_address(scheduler)
        self.scheduler = scheduler.strip()
        self._n_workers = n_workers
        self._timeout_s = float(timeout_s)
        self._cluster = None
        self._client = None
        self._scattered: tuple[Any, Any] | None = None

    # -- lifecycle ---------------------------------------------------------------------------------
    def __enter__(self) -> Evaluator:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Connect to (or start) the cluster; a no-op for the serial evaluator or when already started."""
        if self.scheduler == SERIAL or self._client is not None:
            return
        from dask.distributed import Client, LocalCluster

        if self.scheduler == LOCAL:
            self._cluster = LocalCluster(
                n_workers=self._n_workers or default_workers(),
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                # distributed annotates dashboard_address as str, yet documents None as "no dashboard".
                dashboard_address=None,  # pyright: ignore[reportArgumentType]
                # dashboard_address=None turns the dashboard off, but the scheduler still serves its
                # health and metrics routes, by default on port 8787; put them on a free loopback port.
                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                silence_logs=logging.WARNING,
            )
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(self.scheduler, timeout=f"{self._timeout_s}s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConnectionError(
                    f"could not reach the Dask scheduler at {self.scheduler!r}: {exc}"
                ) from exc
            try:
                self._client.wait_for_workers(1, timeout=self._timeout_s)
            except TimeoutError:
                self.close()
                raise ConnectionError(
                    f"the Dask scheduler at {self.scheduler!r} has no workers (waited "
                    f"{self._timeout_s:g} s); start some with `dask worker {self.scheduler}`"
                ) from None

    def close(self) -> None:
        """Disconnect, and stop the local cluster if this evaluator started one."""
        self._scattered = None
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            cluster, self._cluster = self._cluster, None
            try:
                cluster.close()
            except (UnboundLocalError, asyncio.CancelledError) as err:
                # dask/distributed#8514 (open): sync() raises UnboundLocalError instead of the cancellation
                # when its shutdown coroutine is cancelled; the cluster is down or ends with this process.
                log.warning("the local Dask cluster did not close cleanly: %s: %s", type(err).__name__, err)

    # -- evaluation --------------------------------------------------------------------------------
    @property
    def n_workers(self) -> int:
        """Return the number of workers items are spread over (1 when serial)."""
        if self._client is None:
            return 1
        return max(1, len(self._client.scheduler_info().get("workers", {})))

    @property
    def description(self) -> str:
        """Return where evaluation runs, in words (for progress lines and reports)."""
        if self.scheduler == SERIAL:
            return "serial (this process)"
        where = "local Dask cluster" if self.scheduler == LOCAL else f"Dask scheduler {self.scheduler}"
        return f"{where}, {self.n_workers} worker(s)"

    def map(self, fn: Callable[[Any, Any], Any], context: Any, items: Sequence[Any]) -> list[Any]:
        """Return ``[fn(context, item) for item in items]``, in order, evaluated where this evaluator runs.

        ``fn`` must be importable by the workers (a module-level function of the ``studio`` package).
        Ctrl-C raises :class:`Interrupted` carrying the results finished by then (the rest is cancelled).
        """
        items = list(items)
        if not items:
            return []
        if self.scheduler == SERIAL:
            return _run_serially(fn, context, items)
        self.start()
        client = self._client
        if client is None:
            raise RuntimeError("the Dask client was not started")
        if self._scattered is None or self._scattered[0] is not context:
            self._scattered = (context, client.scatter(context, broadcast=True, hash=False))
        shared = self._scattered[1]
        n_chunks = min(len(items), CHUNKS_PER_WORKER * self.n_workers)
        bounds = [round(i * len(items) / n_chunks) for i in range(n_chunks + 1)]
        chunks = [items[a:b] for a, b in itertools.pairwise(bounds) if b > a]
        futures = client.map(_run_chunk, [fn] * len(chunks), [shared] * len(chunks), chunks, pure=False)
        try:
            # A synchronous client's gather returns the results (an asynchronous one's, a coroutine).
            gathered = cast("list[list[Any]]", client.gather(futures))
        except KeyboardInterrupt:
            finished = [(k, f) for k, f in enumerate(futures) if f.status == "finished"]
            client.cancel([f for f in futures if f.status != "finished"])
            done: dict[int, Any] = {}
            with contextlib.suppress(Exception):  # the cluster may be going down with this Ctrl-C
                results = cast("list[list[Any]]", client.gather([f for _, f in finished]))
                for (k, _), chunk in zip(finished, results):
                    done.update(zip(range(bounds[k], bounds[k + 1]), chunk))
            raise Interrupted(done) from None
        return [result for chunk in gathered for result in chunk]
