"""Errors a user can act on, each mapped to a documented exit code (docs/cli.md).

The command line catches these and prints `file:line: key: message`; anything else is a bug and
keeps its traceback.
"""
from __future__ import annotations

from pathlib import Path

EXIT_PLAN_FOUND = 0
EXIT_NO_PLAN = 1
EXIT_BAD_INPUT = 2
EXIT_BACKEND = 3  # a task-planner backend is missing or broken


class AsymovError(Exception):
    """Base of the errors the command line reports without a traceback."""

    exit_code = EXIT_BAD_INPUT


class InputError(AsymovError):
    """Bad user input: names the file, and where known the key path and the line."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, file: str | Path | None = None, key: str | None = None,
                 line: int | None = None):
        self.message = message
        self.file = str(file) if file is not None else None
        self.key = key
        self.line = line
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = self.file or ""
        if self.line is not None:
            where += f":{self.line}"
        parts = [p for p in (where, self.key) if p]
        return ": ".join(parts + [self.message])


class BackendError(AsymovError):
    """A task planner could not be run or gave output we cannot read."""

    exit_code = EXIT_BACKEND
