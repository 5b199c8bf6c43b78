"""The mutation suite (tools/mutants.py) keeps its teeth: its catalogue still matches the code,
and the fast subset of model and controller mutants, applied to the Python path so that they
stand for the same slip in both paths, is killed by the physics tests they name. The whole
suite runs on demand: ``.venv/bin/python tools/mutants.py``."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))

import mutants


def test_the_catalogue_matches_the_code_and_covers_every_area():
    mutants.validate_catalogue(mutants.CATALOGUE)  # each snippet in its file exactly once
    assert len(mutants.CATALOGUE) >= 30
    areas = {m.area for m in mutants.CATALOGUE}
    assert areas >= {"model", "model-c", "controller", "reference", "mjcf", "checks", "logging"}
    for m in mutants.CATALOGUE:
        if m.area in ("model", "controller", "reference"):
            assert m.python_path, m.name  # the same slip in both: physics must catch it
        if m.area == "mjcf":
            assert m.killers == [mutants.CHECKS], m.name  # the harness's own checks
        if m.area == "mjcf-file":  # what the builder overwrites: the shipped file's own tests
            assert all(k.startswith("tests/test_mjcf") for k in m.killers), m.name


@pytest.mark.slow
def test_the_fast_mutants_are_killed():
    fast = [m for m in mutants.CATALOGUE if m.fast]
    assert len(fast) >= 10
    results = mutants.run_suite(fast, jobs=2, progress=lambda line: None)
    survivors = [(r["name"], r["notes"]) for r in results if not r["killed"]]
    assert not survivors, survivors
