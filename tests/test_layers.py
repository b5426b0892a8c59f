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
