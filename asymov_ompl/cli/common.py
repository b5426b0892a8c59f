"""What every command shares: how user errors are reported and the exit codes (docs/cli.md)."""
from __future__ import annotations

import math
import sys

import click

from ..errors import AsymovError

EXIT_INTERNAL = 4  # a bug: an unexpected exception, or ...
EXIT_REJECTED = EXIT_INTERNAL  # ... a plan the search found that the validator rejected
MAX_SEED = 2**31 - 2  # OMPL is seeded with seed + 1, a positive 32-bit int


class Seconds(click.ParamType):
    """A finite number of seconds > 0 (>= 0 with `zero=True`); nan, inf and negative values are
    refused."""

    name = "seconds"

    def __init__(self, zero: bool = False):
        self.zero = zero

    def convert(self, value, param, ctx):
        try:
            v = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number of seconds", param, ctx)
        if not (math.isfinite(v) and (v >= 0 if self.zero else v > 0)):
            self.fail(f"expected a finite number of seconds {'>=' if self.zero else '>'} 0, got {value}", param, ctx)
        return v


def fail(exc: AsymovError):
    """Report a user-facing error on stderr (no traceback) and exit with its code."""
    click.echo(f"asymov: error: {exc}", err=True)
    sys.exit(exc.exit_code)
