"""``relief-wgpu batch JOB.toml --ray [ADDRESS]``: the job's items rendered by Ray actors (the
``[ray]`` extra, https://docs.ray.io).

A Renderer holds a device, which cannot be pickled, so each actor makes its own and keeps it for
the whole job; items (plain Scenes and paths) travel to the actors in chunks. The actors write
the outputs themselves, by the batch rules (npz before PNG, each atomic; ``--resume`` skips
complete items), so on a cluster of several machines the output folder must be one every node
sees (a shared file system). One GPU per actor where the cluster has GPUs, CPU actors otherwise.

What goes wrong is handled by the driver: an item whose render fails is tried once more on
another actor, then reported; an actor that dies (a killed process, a lost node) is dropped and
the items of its chunk go to the others; Ctrl-C cancels what is in flight. At the end the actors
are killed and the temporary files of writes they were cut short in (a dead actor's, or all of
them after Ctrl-C) removed. The turntables are assembled from the PNGs at the end.
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field

from . import images
from .batch import Item, Job, Report, absolute_job, finish_job, item_digest, item_state, items_to_render, write_item
from .errors import ParameterError, ReliefError
from .progress import Progress

MAX_CHUNK = 64   # items per request at most; a round trip costs about 15 ms here (docs/batch.md)
CHUNKS_PER_ACTOR = 4   # enough chunks to balance the actors and to lose little with one


@dataclass
class RayReport(Report):
    """A batch report, plus the actors used and how many items each node rendered."""

    actors: int = 0
    nodes: Counter = field(default_factory=Counter)


def _ray():
    try:
        import ray
    except ImportError:
        raise ParameterError("--ray needs Ray: pip install 'relief-wgpu[ray]'") from None
    return ray


def _actor_class(ray: object) -> type:
    from .renderer import Renderer

    class RenderActor:
        """One Renderer on one device, rendering and writing the items it is sent."""

        def __init__(self, adapter: str | None, compiler: str | None) -> None:
            from concurrent.futures import ThreadPoolExecutor

            self.renderer = Renderer(adapter=adapter, compiler=compiler)
            self.writers = ThreadPoolExecutor(max_workers=2)   # PNGs encode while the next item renders
            context = ray.get_runtime_context()
            self.node = f"{ray.util.get_node_ip_address()} (node {context.get_node_id()[:8]})"
            self.where = (context.get_node_id(), os.getpid(), *images.temp_owner())

        def process(self) -> tuple[str, int, str, int]:
            """(node id, process id, and the host and pid its temporary files are named with)."""
            return self.where

        def render(self, chunk: list[tuple[int, Item]], aux: tuple[str, ...]) -> tuple[str, list[tuple[int, str]]]:
            """Render and write each item: (this node, [(index, problem or "")])."""
            done, writing = [], []
            with self.renderer.remembering_failures():   # a bad material read once a chunk
                for index, item in chunk:
                    try:
                        digest = item_digest(item)   # before the render reads the files it stamps
                        result = self.renderer.render(item.scene, aux)
                        writing.append((index, self.writers.submit(write_item, item, digest, result.color,
                                                                   result.aux)))
                    except ReliefError as exc:
                        done.append((index, str(exc)))
            for index, future in writing:
                try:
                    future.result()
                    done.append((index, ""))
                except ReliefError as exc:
                    done.append((index, str(exc)))
            return self.node, done

    return ray.remote(max_restarts=0, max_task_retries=0)(RenderActor)


def _check_reachable(address: str | None, timeout_s: float = 5.0) -> None:
    """Refuse a ``host:port`` (or ``ray://host:port``) that nothing answers on: ``ray.init``
    retries such an address for minutes, printing a warning every 30 s, before it gives up."""
    if not address or address in ("auto", "local"):
        return
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        raise ParameterError(f"--ray {address}: not an address: give HOST:PORT (the head node's GCS port, "
                             "6379 by default), 'auto' for the cluster running here, or --ray alone")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise ParameterError(f"--ray {address}: nothing answers there ({exc.strerror or exc}): start the "
                             "cluster (`ray start --head`), check the address, or --ray alone for a local "
                             "one") from None


def run_ray_job(job: Job, address: str | None = None, actors: int | None = None, resume: bool = False,
                quiet: bool = False, chunk: int | None = None, adapter: str | None = None, compiler: str | None = None,
                on_chunk: Callable[[list[object]], None] | None = None) -> RayReport:
    """Render ``job`` on Ray actors. ``address``: None, "" or "local" for a local cluster, else as ``ray.init``
    takes it ("auto": the running cluster). ``actors``: default one per GPU of the cluster, else 2.
    ``chunk``: items per request, by default the job split into CHUNKS_PER_ACTOR chunks per actor
    (at most MAX_CHUNK items each). ``on_chunk(busy)`` is called after each finished chunk with the
    actors that still have one in flight (tests use it to kill one)."""
    ray = _ray()
    job = absolute_job(job)   # the actors' working folder is the cluster's, not this one's
    report = RayReport()
    start = time.perf_counter()
    progress = Progress(len(job.items), "img", enabled=False if quiet else None)
    todo = items_to_render(job, report, progress, resume)
    if not todo:   # nothing to render: no cluster, no actors
        return finish_job(job, report, start)
    started = not ray.is_initialized()
    started_actors: list[object] = []   # all of them, to kill even if Ctrl-C comes while they start
    pool: list[object] = []             # those that made a Renderer and are alive
    processes: list[tuple[str, int, str, int]] = []
    in_flight: dict[object, tuple[object, list[tuple[int, Item]]]] = {}
    try:
        if started:   # inside the try: a Ctrl-C while the cluster starts still shuts it down
            sigterm = signal.getsignal(signal.SIGTERM)
            _check_reachable(address)
            try:
                ray.init(address=None if address in ("", "local") else address, include_dashboard=False,
                         log_to_driver=False, configure_logging=False)
            except ConnectionError as exc:   # "auto" with no cluster running, a wrong address
                raise ParameterError(f"--ray {address}: no Ray cluster there ({str(exc).splitlines()[0]}): start "
                                     "one (`ray start --head`), give its address, or --ray alone for a local one") \
                    from None
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGTERM, sigterm)   # ray's own handler would skip this cleanup
        resources = ray.cluster_resources()
        gpus = int(resources.get("GPU", 0))
        count = actors or gpus or 2
        share = {"num_gpus": 1} if gpus else {"num_cpus": min(1.0, resources.get("CPU", 1) / count)}
        actor_class = _actor_class(ray)
        for _ in range(count):   # one by one: a Ctrl-C meanwhile kills those already made
            started_actors.append(actor_class.options(**share).remote(adapter, compiler))
        reasons = []
        for actor in started_actors:   # an actor whose node has no device is dropped, and said so
            try:
                processes.append(ray.get(actor.process.remote()))
                pool.append(actor)
            except ray.exceptions.RayActorError as exc:
                reasons.append(str(exc).strip().splitlines()[-1])
        if not pool:
            raise ReliefError(f"no Ray actor could make a Renderer: {reasons[0]}")
        for reason in reasons:
            print(f"relief-wgpu batch: a Ray actor could not start ({reason}); going on without it", file=sys.stderr)
        report.actors = len(pool)
        chunk = chunk or max(1, min(MAX_CHUNK, -(-len(todo) // (len(pool) * CHUNKS_PER_ACTOR))))
        queue = deque(todo[k:k + chunk] for k in range(0, len(todo), chunk))
        tried: dict[int, object] = {}   # item index -> the actor its first attempt failed on
        idle = deque(pool)
        while queue or in_flight:
            _dispatch(queue, idle, in_flight, tried, job.aux)
            if not in_flight:
                break   # work left but no actor alive: reported below
            ready = _wait(ray, list(in_flight))
            actor, sent = in_flight.pop(ready[0])
            try:
                node, results = ray.get(ready[0])
            except ray.exceptions.RayActorError:
                pool.remove(actor)            # dead: its chunk goes to the others
                queue.appendleft(sent)
                continue
            idle.append(actor)
            for index, problem in results:
                item = job.items[index]
                if not problem:
                    report.written += 1
                    report.nodes[node] += 1
                    progress.step(item.path.name)
                elif index not in tried and len(pool) > 1:
                    tried[index] = actor      # once more, elsewhere
                    queue.append([(index, item)])
                else:
                    report.failures.append((str(item.path), f"{problem} (on {node})"))
                    progress.step(f"FAILED {item.path.name}")
            if on_chunk:
                on_chunk([a for a, _ in in_flight.values()])
        for sent in queue:
            for _, item in sent:
                if item_state(item, job.aux) == "done":   # written whole before its actor died
                    report.written += 1
                else:
                    report.failures.append((str(item.path), "every Ray actor died before rendering it"))
    finally:
        # Killing an actor cancels its task (Ctrl-C) and may cut a write short, as a dead actor's
        # was: once they have exited, their temporary files go, not other shards'.
        _kill(ray, started_actors, processes)
        writers = {(host, pid) for _, _, host, pid in processes}
        for folder in {item.path.parent for item in job.items if item.path.parent.is_dir()}:
            images.remove_stale_temporaries(folder, writers)
        if started and ray.is_initialized():
            ray.shutdown()
    return finish_job(job, report, start)


def _wait(ray: object, pending: list[object]) -> list[object]:
    """ray.wait for one result. A signal handled while Ray's C code waits (SIGTERM's Terminated,
    Ctrl-C) comes out of it as a SystemError caused by that exception: raised as itself here, so
    the command ends as it does on that signal anywhere else."""
    try:
        return ray.wait(pending, num_returns=1)[0]
    except SystemError as exc:
        if isinstance(exc.__cause__, BaseException) and not isinstance(exc.__cause__, Exception):
            raise exc.__cause__ from None
        raise


def _dispatch(queue: deque, idle: deque, in_flight: dict, tried: dict[int, object], aux: tuple[str, ...]) -> None:
    """Send chunks to idle actors; a retried item goes to an actor other than the one it failed on."""
    while queue and idle:
        sent = queue.popleft()
        failed_on = tried.get(sent[0][0]) if len(sent) == 1 else None
        actor = next((a for a in idle if a is not failed_on), idle[0])
        idle.remove(actor)
        in_flight[actor.render.remote(sent, aux)] = (actor, sent)


def _kill(ray: object, actors: list[object], processes: list[tuple[str, int, str, int]] = (),
          grace: float = 2.0) -> None:
    """Kill the actors. Given their ``processes``, also wait until they have exited, so that none is
    still writing a file: those on this node by their process ids, the others for ``grace`` seconds
    (Ray reports an actor dead before its process has gone)."""
    for actor in actors:
        try:
            ray.kill(actor)
        except Exception:  # already gone: nothing to stop
            pass
    if not processes:
        return
    here = ray.get_runtime_context().get_node_id()
    deadline = time.monotonic() + 30
    for node, pid, _, _ in processes:
        while node == here and time.monotonic() < deadline:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.05)
    if any(node != here for node, *_ in processes):
        time.sleep(grace)
