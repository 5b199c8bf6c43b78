"""The robustness campaign (``tools/campaign.py``): its generator, and a fast deterministic sample
of its cases run against the real ``ballbot`` command.

Each sampled case runs ``ballbot`` in a subprocess of its own session, in a fresh folder seeded
with a user's files, and is classified (tracebacks, hangs, orphans, lost or changed user files,
non-strict JSON, unclear messages, stray files, failed reruns, incomplete outputs, setup
failures). The sample is cheap cases only, spread over the families (about 25-45 s on 2 cores);
the full campaign (540 cases) is ``.venv/bin/python tools/campaign.py``.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path

import pytest

CAMPAIGN = Path(__file__).resolve().parents[1] / "tools" / "campaign.py"

#: cases in the test suite's sample
SAMPLE = 20


def _campaign():
    spec = importlib.util.spec_from_file_location("ballbot_campaign", CAMPAIGN)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_the_generated_campaign_is_deterministic_and_covers_every_command():
    campaign = _campaign()
    cases = campaign.Generator(0).generate(540)
    assert len(cases) == 540 and len({c.id for c in cases}) == 540
    assert {c.command for c in cases} >= set(campaign.SUBCOMMANDS)
    again = campaign.Generator(0).generate(540)
    assert [c.command_line() for c in cases] == [c.command_line() for c in again]
    # a case is the same whatever the campaign's size (--case ID reproduces it)
    assert campaign.Generator(0).case("params", 12).argv == next(
        c.argv for c in cases if c.id == "params-012"
    )
    families = {c.family for c in cases}
    assert families == set(campaign.Generator.FAMILIES)
    sample = campaign.select_sample(cases, SAMPLE, 0)
    assert len(sample) == SAMPLE and len({c.family for c in sample}) >= 10


#: a stand-in for ``ballbot`` that commits one defect per first argument
FAKE_BALLBOT = """#!/bin/sh
case "$1" in
  ok) mkdir -p out && echo '{"a": null}' > out/summary.json ;;
  orphan) (sleep 60 &) ;;
  escape) setsid sleep 60 & ;;
  traceback) echo 'Traceback (most recent call last):' >&2; echo 'ValueError: x' >&2; exit 1 ;;
  segfault) kill -SEGV $$ ;;
  status) exit 3 ;;
  hang) sleep 60 ;;
  lose) rm -f notes.txt ;;
  touch) echo more >> .notes.partial-999999-keep/keep.txt ;;
  nan) mkdir -p out && echo '{"a": NaN}' > out/summary.json ;;
  warn) echo 'x.py:1: RuntimeWarning: overflow' >&2 ;;
  mute) exit 2 ;;
  said) echo 'ballbot: error: bad flag' >&2; exit 2 ;;
  stray) echo x > MUJOCO_LOG.TXT ;;
  stage) mkdir -p .ballbot-partial-77-abc && echo '{}' > .ballbot-partial-77-abc/.ballbot-stage.json ;;
  redirect) f=$(readlink -f /proc/$$/fd/1); echo new > "$f.x"; mv "$f.x" "$f" ;;
esac
"""

#: what the classifier must say of each (no category: a clean case)
EXPECTED = {
    "ok": set(), "said": set(), "orphan": {"orphans"}, "escape": {"orphans"},
    "traceback": {"tracebacks"}, "segfault": {"tracebacks"}, "status": {"tracebacks"},
    "hang": {"hangs"}, "lose": {"lost_files"}, "touch": {"lost_files"},
    "nan": {"nonstrict_json"}, "warn": {"unclear_messages"}, "mute": {"unclear_messages"},
    "stray": {"stray_files"}, "stage": {"stray_files"}, "redirect": {"lost_files"},
}  # fmt: skip


def test_the_classifier_sees_each_kind_of_defect(tmp_path):
    """Against a fake ballbot that commits one defect per case, each case lands in exactly its
    category (and the clean ones in none): the campaign's zeros mean something."""
    campaign = _campaign()
    fake = tmp_path / "bin" / "ballbot"
    fake.parent.mkdir()
    fake.write_text(FAKE_BALLBOT)
    fake.chmod(0o755)
    runner = campaign.Campaign(fake, tmp_path / "work", 1, 0, True, False, 1.0)
    runner.orphan_grace = 1.0
    for what, expected in EXPECTED.items():
        case = campaign.Case(f"fake-{what}", "fake", what, [what, "--out", "out"], timeout=3)
        result = runner.run_case(case)
        assert set(result["categories"]) == expected, (what, result["categories"])
    mark = f"{campaign.TOKEN_VAR}=fake-".encode()
    left = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            environ = Path(f"/proc/{pid}/environ").read_bytes()
        except OSError:
            continue
        if any(v.startswith(mark) for v in environ.split(b"\0")):
            left.append(pid)
    assert not left, f"the campaign left processes behind: {left}"


@pytest.mark.slow
def test_a_sample_of_the_campaign_finds_no_defect(tmp_path):
    campaign = _campaign()
    report = tmp_path / "campaign.json"
    status = campaign.main(
        ["--sample", str(SAMPLE), "--jobs", "2", "--quiet", "--json", str(report),
         "--workdir", str(tmp_path / "work")]
    )  # fmt: skip
    data = json.loads(report.read_text())
    failures = "\n".join(
        f"{f['id']}: ballbot {' '.join(map(str, f['runs']['main']['argv'])) if 'runs' in f else ''}"
        f"\n    {json.dumps(f['categories'], ensure_ascii=False)[:600]}"
        for f in data["failures"]
    )
    assert data["tally"]["cases"] == SAMPLE
    assert {c: data["tally"][c] for c in campaign.CATEGORIES} == dict.fromkeys(
        campaign.CATEGORIES, 0
    ), failures
    assert status == 0
