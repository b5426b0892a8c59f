"""Shared fixtures: the GHTP-3 files and one planner run of instance (1), made once per session."""
import gzip
import json
from pathlib import Path

import pytest

from support import DOMAIN, PROBLEM, SCENE1, asymov


@pytest.fixture(scope="session")
def instance1_json(tmp_path_factory) -> Path:
    """The JSON plan of `asymov plan` on instance (1), seed 1 (a fresh process: OMPL's seed)."""
    cache = tmp_path_factory.getbasetemp() / "asymov-roadmaps"
    out = tmp_path_factory.mktemp("instance1") / "plan.json"
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--seed", 1, "--json", out, "--roadmap-cache", cache, "--quiet",
               timeout=600)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="session")
def instance1_doc(instance1_json) -> dict:
    return json.loads(instance1_json.read_text())


@pytest.fixture(scope="session")
def ghtp3_two_json(tmp_path_factory) -> Path:
    """The JSON plan of `asymov plan` on GHTP-3 (1) with two fork-lifts (domains/ghtp3-two), seed 1."""
    two = DOMAIN.parent.parent / "ghtp3-two"
    cache = tmp_path_factory.getbasetemp() / "asymov-roadmaps-two"
    out = tmp_path_factory.mktemp("ghtp3-two") / "plan.json"
    r = asymov("plan", DOMAIN, two / "problem.pddl", two / "scene.yaml", "--seed", 1, "--json", out,
               "--roadmap-cache", cache, "--quiet", timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


@pytest.fixture(scope="session")
def arm_relay_json(tmp_path_factory) -> Path:
    """The JSON plan of `asymov plan` on domains/arm-relay (two Panda arms), seed 1, with Kairos
    (the validator's and the renderer's tests edit this plan at known steps; the default
    backend's plan is tested in test_two_arms.py); the roadmaps (and grasps) cached beside the
    scene, as a user's second run has them."""
    root = DOMAIN.parent.parent
    out = tmp_path_factory.mktemp("arm-relay") / "plan.json"
    r = asymov("plan", root / "relay" / "domain.pddl", root / "arm-relay" / "problem.pddl",
               root / "arm-relay" / "scene.yaml", "--seed", 1, "--task-planner", "kairos", "--json", out,
               "--quiet", "--time-limit", 600, timeout=900)  # (no time is asserted: a cold cache on a slow machine)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


@pytest.fixture(scope="session")
def fetch_json(tmp_path_factory) -> Path:
    """The JSON plan of `asymov plan` on domains/fetch (a Panda and a mobile base), seed 1, with
    Kairos (the validator's tests edit this plan at known steps; the default backend's plan is
    tested in test_mixed.py); the roadmaps and grasps cached beside the scene."""
    root = DOMAIN.parent.parent
    out = tmp_path_factory.mktemp("fetch") / "plan.json"
    r = asymov("plan", root / "relay" / "domain.pddl", root / "fetch" / "problem.pddl", root / "fetch" / "scene.yaml",
               "--seed", 1, "--task-planner", "kairos", "--json", out, "--quiet", "--time-limit", 600, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


PLANS = Path(__file__).parent / "data" / "plans"


def _kept_plan(tmp_path_factory, name: str) -> Path:
    """A plan document as the planner once made it (tests/data/plans/README.md), unpacked."""
    out = tmp_path_factory.mktemp(name) / "plan.json"
    out.write_bytes(gzip.decompress((PLANS / f"{name}.json.gz").read_bytes()))
    return out


@pytest.fixture(scope="session")
def fetch_kept_json(tmp_path_factory) -> Path:
    """domains/fetch, seed 1, Kairos, as planned at 6d50deb: the validator's tests edit it at known
    steps, whatever the search gives today."""
    return _kept_plan(tmp_path_factory, "fetch-seed1-kairos")


@pytest.fixture(scope="session")
def arm_relay_kept_json(tmp_path_factory) -> Path:
    """domains/arm-relay, seed 1, Kairos, as planned at 6d50deb (as fetch_kept_json)."""
    return _kept_plan(tmp_path_factory, "arm-relay-seed1-kairos")


@pytest.fixture(scope="session")
def passing_kept_json(tmp_path_factory) -> Path:
    """domains/passing, seed 0, state-space, as planned at 7f60094 (as fetch_kept_json)."""
    return _kept_plan(tmp_path_factory, "passing-seed0")
