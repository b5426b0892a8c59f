"""`asymov bench SUITE`: every instance of a suite over seeds 0..runs-1, summarized (docs/bench.md)."""
from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from pathlib import Path

import click

from ..errors import AsymovError, InputError
from .common import fail


@click.command()
@click.argument("suite", type=click.Path(dir_okay=False))
@click.option("--runs", type=click.IntRange(min=1), help="Runs per instance, seeds 0..N-1 [default: the suite's runs].")
@click.option("--jobs", type=click.IntRange(min=1),
              help="Runs at a time [default: 1 locally; on a cluster, as many as it schedules].")
@click.option("--out", type=click.Path(file_okay=False), default="results", show_default=True,
              help="Folder for the records, the summary and the OMPL logs.")
@click.option("--instances", help="Run only these instance ids, comma-separated (e.g. 1,2).")
@click.option("--executor", type=click.Choice(["local", "ray"]), default="local", show_default=True,
              help="Where runs execute: subprocesses here, or tasks on a Ray cluster.")
@click.option("--address", help="The Ray cluster's address (host:port) [default: start a local one].")
@click.option("--check", "baseline", type=click.Path(dir_okay=False),
              help="Compare with a baseline summary.json; exit 1 on a regression beyond the suite's tolerances.")
@click.option("--quiet", is_flag=True, help="No progress lines.")
def bench(suite, runs, jobs, out, instances, executor, address, baseline, quiet):
    """Benchmark: the paper's Table 1 columns and success rate for every instance of SUITE."""
    from ..bench.executors import run_batch
    from ..bench.guard import check, load_baseline
    from ..bench.report import machine, prepare_out, summarize, table, write_outputs
    from ..bench.runner import make_specs
    from ..bench.suite import load_suite

    if address and executor == "local":
        raise click.UsageError("--address needs --executor ray")
    try:
        select = [s.strip() for s in instances.split(",") if s.strip()] if instances is not None else None
        if select == []:
            raise InputError("--instances: expected instance ids such as 1,2")
        spec = load_suite(suite, select)
        base = load_baseline(baseline, spec.name) if baseline else None
        prepare_out(Path(out))  # before the first run
        runs = runs or spec.runs
        meta = {**machine(), "runs": runs, "jobs": jobs or (1 if executor == "local" else None),
                "executor": executor}
        t0 = time.perf_counter()
        with _exit_on_sigterm():
            records = run_batch(make_specs(spec, runs), executor, jobs, address, None if quiet else _progress)
        meta["wall_time_s"] = round(time.perf_counter() - t0, 2)
    except AsymovError as exc:
        fail(exc)
    summary = summarize(spec, records, meta)
    try:
        written = write_outputs(Path(out), spec, records, summary)
    except OSError as e:
        fail(InputError(f"cannot write the outputs: {e}", file=out))
    click.echo(table(summary), nl=False)
    if not quiet:
        click.echo(f"{len(records)} runs in {meta['wall_time_s']:.1f} s; wrote {', '.join(str(p) for p in written)}")
    if base is not None:
        findings = check(summary, base, spec.tolerances)
        regressed = any(v == "REGRESSION" for v, _ in findings)
        click.echo(f"check against {baseline}: {'REGRESSION' if regressed else 'ok'}")
        for verdict, line in sorted(findings, key=lambda f: f[0] != "REGRESSION"):
            click.echo(f"  {verdict:10s} {line}")
        if regressed:
            sys.exit(1)


@contextlib.contextmanager
def _exit_on_sigterm():
    """The planners run in sessions of their own: on SIGTERM unwind, so the executor ends them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, lambda *_: sys.exit(128 + signal.SIGTERM))
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _progress(record: dict, done: int, total: int) -> None:
    st = record.get("stats") or {}
    what = record["outcome"]
    if record["solved"]:
        what += (f", {st.get('cpu_time_s', 0):.3f} s CPU, {st.get('steps')} steps, "
                 f"{st.get('connectivities_explored')} connectivities, length {st.get('plan_length')}")
    elif record["reason"]:
        what += f": {record['reason']}"
    wall = record.get("process_time_s")
    tail = f" (process {wall:.1f} s)" if wall is not None else ""
    click.echo(f"[{done:{len(str(total))}d}/{total}] ({record['instance']}) seed {record['seed']}: {what}{tail}",
               err=True)


if __name__ == "__main__":  # until `bench` is registered in the `asymov` group
    bench()
