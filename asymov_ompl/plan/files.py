"""Writing outputs so that a finished plan is never lost: every output path is checked before the
search starts, and every file is written whole or not at all (a temporary file beside it, then a
rename), never half-written.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from ..errors import InputError


def check_writable(path: str | Path, option: str) -> Path:
    """The path, or an InputError naming the option, when nothing can be written there."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise InputError(f"{path} is a directory: give a file name", key=option)
    if not parent.is_dir():
        what = "is not a directory" if parent.exists() else "does not exist"
        raise InputError(f"cannot write {path}: the directory {parent} {what}", key=option)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"cannot write {path}: the directory {parent} is not writable", key=option)
    return path


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """A temporary path beside `path` (same suffix) to write to; renamed to `path` when the block
    ends without an error, removed otherwise."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent if str(path.parent) else ".")
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; a plain file's mode instead
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
