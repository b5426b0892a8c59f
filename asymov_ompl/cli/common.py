"""What every command shares: how user errors are reported and the exit codes (docs/cli.md)."""
from __future__ import annotations

import sys

import click

from ..errors import AsymovError

EXIT_REJECTED = 4  # a plan the search found was rejected by the validator: a bug


def fail(exc: AsymovError):
    """Report a user-facing error on stderr (no traceback) and exit with its code."""
    click.echo(f"asymov: error: {exc}", err=True)
    sys.exit(exc.exit_code)
