"""The `asymov` command line (docs/cli.md): one module per group of commands.

Exit codes: 0 plan found (or input valid / plan valid); 1 no plan within the limits (or plan
invalid); 2 bad input; 3 task-planner backend unusable; 4 internal error (a bug: a plan the planner
found was rejected by the independent validator, or an unexpected exception; please report it);
130 interrupted (Ctrl-C), 143 terminated (SIGTERM).
"""
from __future__ import annotations

import signal
import sys
import traceback

import click

from .. import __version__
from .bench import bench
from .common import EXIT_INTERNAL
from .commands import check, plan, validate
from .render import render


def _version(ctx, _param, value):
    """`asymov --version`: the version, the platform, and each task-planner backend found here."""
    if not value or ctx.resilient_parsing:
        return
    from ..symbolic.taskplanners import DEFAULT_BACKEND, backend_report, platform_name

    click.echo(f"asymov {__version__} on {platform_name()}")
    click.echo("task planners:")
    for name, (ok, what) in backend_report().items():
        mark = " (default)" if name == DEFAULT_BACKEND else ""
        click.echo(f"  {name}{mark}: {what if ok else 'not usable: ' + what}")
    ctx.exit()


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True, callback=_version,
              help="Show the version, the platform and the task planners found, then exit.")
def main():
    """Hybrid task-and-motion planning (aSyMov on OMPL and coal)."""


for command in (plan, check, validate, render, bench):
    main.add_command(command)


class Stopped(BaseException):
    """Raised by the SIGINT and SIGTERM handlers: unwinds the run (temporary files, the cache's
    atomic writes) and ends it with one line and a documented code, not a traceback."""

    def __init__(self, signum: int):
        self.signum = signum


def _stop(signum, _frame):
    raise Stopped(signum)


def entry() -> None:
    """The `asymov` executable: the command group, with signals and internal errors handled."""
    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    try:
        main()
    except Stopped as s:
        name = "interrupted" if s.signum == signal.SIGINT else "terminated"
        click.echo(f"asymov: {name}: stopped before the end; nothing was written", err=True)
        sys.exit(128 + s.signum)
    except Exception as exc:  # a bug: say so, with what a report needs
        click.echo(f"asymov: internal error: {type(exc).__name__}: {exc} (a bug: please report it "
                   f"with the traceback below)", err=True)
        traceback.print_exc()
        sys.exit(EXIT_INTERNAL)
