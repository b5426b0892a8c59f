"""The package's shape, checked from its source: one import style inside the package."""
import re

from support import ROOT


def test_the_package_imports_itself_relatively_only():
    absolute = re.compile(r"^\s*(from|import) asymov_ompl\b", re.M)
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "asymov_ompl").rglob("*.py")
                 if absolute.search(p.read_text())]
    assert offenders == []


def test_planning_does_not_load_the_drawing_library():
    """matplotlib costs a third of a second at start-up: only drawing a plan may import it."""
    import subprocess
    import sys

    code = ("import sys, asymov_ompl.cli, asymov_ompl.planning, asymov_ompl.checker.validate; "
            "print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "False"


def test_the_search_sees_geometry_only_through_the_oracle():
    """search/ imports nothing of the roadmaps, the collision checks, the oracle's implementation,
    coal or OMPL: all it knows of geometry is search/oracle.py."""
    import subprocess
    import sys

    forbidden = ("asymov_ompl.roadmaps", "asymov_ompl.geometry", "asymov_ompl.oracle", "coal", "ompl")
    code = ("import sys, asymov_ompl.search.planner, asymov_ompl.search.heuristic; "
            f"print(sorted(m for m in sys.modules if m.startswith({forbidden!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"
