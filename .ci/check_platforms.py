"""Every pinned dependency, with everything it pulls in, resolves to binary wheels on each platform
users run: Linux x86_64 and Linux aarch64, CPython 3.11 (the extras too).

pip evaluates environment markers against the machine it runs on, not the --platform asked for,
so the markers of our own requirements are evaluated here for each target first. (Markers inside
our dependencies' own metadata are still evaluated for this machine: a known limit of the check.)

    python .ci/check_platforms.py        # exit 0: all resolve; 1: names what does not
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

try:
    from packaging.requirements import Requirement
except ImportError:  # pip's own copy
    from pip._vendor.packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parent.parent
PYTHON = "3.11"
TARGETS = {  # machine -> pip platform tags (newest first) and the marker environment
    "x86_64": ["manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64"],
    "aarch64": ["manylinux_2_28_aarch64", "manylinux_2_17_aarch64", "manylinux2014_aarch64"],
}


def requirements(machine: str) -> list[str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(project["dependencies"])
    for extra in project.get("optional-dependencies", {}).values():
        reqs += extra
    env = {"platform_machine": machine, "sys_platform": "linux", "platform_system": "Linux",
           "python_version": PYTHON, "python_full_version": PYTHON + ".0",
           "implementation_name": "cpython", "os_name": "posix", "extra": ""}
    out = []
    for text in reqs:
        r = Requirement(text)
        if r.marker is None or r.marker.evaluate(env):
            r.marker = None
            out.append(str(r))
    return out


def main() -> int:
    failed = []
    for machine, tags in TARGETS.items():
        reqs = requirements(machine)
        with tempfile.TemporaryDirectory() as target:
            cmd = [sys.executable, "-m", "pip", "install", "--dry-run", "--ignore-installed", "--quiet",
                   "--only-binary=:all:", "--python-version", PYTHON, "--implementation", "cp",
                   "--target", target, *(f"--platform={t}" for t in tags), *reqs]
            r = subprocess.run(cmd, capture_output=True, text=True)
        lines = [x for x in (r.stdout + r.stderr).splitlines() if "ERROR" in x]
        verdict = "ok" if r.returncode == 0 else "FAILS"
        print(f"linux {machine}, CPython {PYTHON}: {len(reqs)} pinned requirements: {verdict}")
        if r.returncode != 0:
            failed.append(machine)
            print("\n".join("  " + x for x in lines or (r.stdout + r.stderr).splitlines()[-5:]))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
