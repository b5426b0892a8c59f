"""The package's shape, checked from its source: one import style inside the package."""
import re

from support import ROOT


def test_the_package_imports_itself_relatively_only():
    absolute = re.compile(r"^\s*(from|import) asymov_ompl\b", re.M)
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "asymov_ompl").rglob("*.py")
                 if absolute.search(p.read_text())]
    assert offenders == []
