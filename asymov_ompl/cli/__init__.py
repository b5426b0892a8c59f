"""The `asymov` command line (docs/cli.md): one module per group of commands.

Exit codes: 0 plan found (or input valid / plan valid); 1 no plan within the limits (or plan
invalid); 2 bad input; 3 task-planner backend unusable; 4 internal error: a plan the planner found
was rejected by the independent validator (a bug: please report it).
"""
from __future__ import annotations

import click

from .. import __version__
from .bench import bench
from .commands import check, plan, validate
from .render import render


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="asymov")
def main():
    """Hybrid task-and-motion planning (aSyMov on OMPL and coal)."""


for command in (plan, check, validate, render, bench):
    main.add_command(command)
