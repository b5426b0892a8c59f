"""What every reader of a user's input file checks first: that it is a regular file (not a
directory, a FIFO or a device such as /dev/zero, whose size reads as 0) of a bounded size, and
that JSON nested beyond Python's recursion limit is bad input, not a crash. Shared by the scene,
PDDL and plan readers (the validator's included: these are file readers)."""
from __future__ import annotations

import json
import os
import stat
from pathlib import Path

from .errors import InputError

MAX_INPUT_BYTES = 50_000_000  # PDDL and plan files (a scene has its own, smaller limit)


def check_regular(path: str | os.PathLike, noun: str, limit: int = MAX_INPUT_BYTES) -> None:
    """An InputError naming the file unless it is a regular file of at most `limit` bytes; a
    missing file is left to the caller's own message."""
    try:
        st = os.stat(path)
    except OSError:
        return  # the caller's read reports it in its words
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (a device, a FIFO or a socket)"
        raise InputError(f"a {noun} was expected, and this is {kind}", file=path)
    if st.st_size > limit:
        raise InputError(f"the {noun} is larger than {limit // 1_000_000} MB", file=path)


def read_json(path: str | os.PathLike, noun: str = "plan file"):
    """A JSON document from a file: unreadable, invalid or too deeply nested JSON is an InputError
    naming the file (and the line)."""
    path = Path(path)
    check_regular(path, noun)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"cannot read {noun}: {e}", file=path) from None
    except json.JSONDecodeError as e:
        raise InputError(f"invalid JSON: {e.msg} (column {e.colno})", file=path, line=e.lineno) from None
    except RecursionError:
        raise InputError("the JSON is nested too deeply", file=path) from None
