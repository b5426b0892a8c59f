"""Where runs execute: here (threads, each waiting on its planner process) or on a Ray cluster.

Every executor calls the same `run_one(spec) -> record`, and turns a run it could not carry out
(a worker lost, an exception) into a failed record, so a batch always yields one record per spec.
"""
from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from typing import Callable

from ..errors import EXIT_BACKEND, AsymovError
from .runner import RunSpec, failed_record, kill_running, run_one

EXECUTORS = ("local", "ray")
Progress = Callable[[dict, int, int], None]  # (record, runs done, runs in all)


class ExecutorError(AsymovError):
    """The executor asked for cannot be used (package missing, cluster unreachable)."""

    exit_code = EXIT_BACKEND


def run_batch(specs: list[RunSpec], executor: str = "local", jobs: int | None = None,
              address: str | None = None, progress: Progress | None = None,
              fn: Callable[[RunSpec], dict] = run_one) -> list[dict]:
    """Run every spec; records come back in the order of `specs`."""
    records: list[dict | None] = [None] * len(specs)
    count = 0

    def done(i: int, record: dict) -> None:
        nonlocal count
        records[i], count = record, count + 1
        if progress:
            progress(record, count, len(specs))

    if executor == "local":
        _local(specs, jobs or 1, fn, done)
    elif executor == "ray":
        _ray(specs, jobs, address, fn, done)
    else:
        raise ExecutorError(f"unknown executor '{executor}'; choose from: {', '.join(EXECUTORS)}")
    return records


def _local(specs, jobs, fn, done) -> None:
    pool = ThreadPoolExecutor(max_workers=jobs)
    futures = {pool.submit(fn, s): i for i, s in enumerate(specs)}
    try:
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for f in finished:
                i = futures[f]
                try:
                    done(i, f.result())
                except Exception as e:  # a bug in the runner must not lose the other runs
                    done(i, failed_record(specs[i], f"bench error: {e!r}"))
    except BaseException:  # Ctrl-C: end the planner processes, which run in sessions of their own
        pool.shutdown(wait=False, cancel_futures=True)
        kill_running()
        raise
    pool.shutdown()


def _ray(specs, jobs, address, fn, done) -> None:
    """Submit to a Ray cluster (`address`, or a local one when None); at most `jobs` in flight."""
    try:
        import ray
    except ImportError:
        raise ExecutorError("--executor ray needs the 'ray' package: pip install ray") from None
    try:
        ray.init(address=address, log_to_driver=False, configure_logging=False)
    except Exception as e:
        raise ExecutorError(f"cannot reach the Ray cluster at {address or '(local)'}: {e}") from None
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(fn)
        waiting = list(enumerate(specs))[::-1]
        running: dict = {}
        while waiting or running:
            while waiting and (jobs is None or len(running) < jobs):
                i, s = waiting.pop()
                running[task.remote(s)] = i
            ready, _ = ray.wait(list(running), num_returns=1)
            i = running.pop(ready[0])
            try:
                done(i, ray.get(ready[0]))
            except Exception as e:  # the worker died, or run_one raised there
                done(i, failed_record(specs[i], f"ray: {type(e).__name__}: {(str(e).splitlines() or [''])[0]}"))
    finally:
        ray.shutdown()
