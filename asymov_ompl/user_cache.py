"""The user's cache directory: what reading the inputs keeps between processes (the PDDL parsers'
LALR tables, the digests of scenes that passed the schema), so a second run reads faster. It
is never an error: a directory that cannot be made or written is skipped, silently, and what it
holds is only ever a shortcut to a result the run would compute the same way.

$ASYMOV_CACHE names it (`off`: keep nothing); $ASYMOV_PARSER_CACHE, its former name, is still
read; else $XDG_CACHE_HOME/asymov-ompl, else ~/.cache/asymov-ompl.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

CACHE_ENV = "ASYMOV_CACHE"
FORMER_CACHE_ENV = "ASYMOV_PARSER_CACHE"
MAX_MARKS = 512  # digests kept per kind; the oldest go first


def cache_dir() -> Path | None:
    """The directory (not made yet), or None when the user turned the cache off."""
    chosen = os.environ.get(CACHE_ENV) or os.environ.get(FORMER_CACHE_ENV)
    if chosen == "off":
        return None
    if chosen:
        return Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "asymov-ompl"


def subdir(name: str = "") -> Path | None:
    """`cache_dir()/name` (the directory itself for ""), made; None when off or it cannot be made."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        (folder / name).mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return folder / name


def digest(*texts: str) -> str:
    return hashlib.sha256("\0".join(texts).encode()).hexdigest()


def marked(kind: str, key: str) -> bool:
    """Whether `key` (a digest) was marked under `kind` by an earlier run."""
    folder = cache_dir()
    return folder is not None and (folder / kind / key).is_file()


def mark(kind: str, key: str) -> None:
    """Remember `key` under `kind` (an empty file named by it), keeping the newest MAX_MARKS."""
    folder = subdir(kind)
    if folder is None:
        return
    try:
        (folder / key).touch()
        marks = list(folder.iterdir())
        if len(marks) > MAX_MARKS:
            marks.sort(key=lambda p: p.stat().st_mtime)
            for old in marks[:len(marks) - MAX_MARKS]:
                old.unlink(missing_ok=True)
    except OSError:
        pass
