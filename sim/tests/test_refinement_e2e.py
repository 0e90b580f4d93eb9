"""End to end (what `make demo` shows, checked): the skill learned from the embedded
demonstrations fails its relative insertion; the simulated teacher refines it in teach mode
(at most 3 passes per insertion); the refined skill, played autonomously, assembles the tubes
and places them by the ground-truth criteria (relative depth >= 90 % within 2 deg, seated
within 3 mm, no joint or torque limit exceeded)."""

from __future__ import annotations

import importlib.util
import json
import os
import pathlib

import pytest

learn = pytest.importorskip("pbd.learn")

REPO = pathlib.Path(__file__).resolve().parents[2]


def load(name):
    spec = importlib.util.spec_from_file_location(name, REPO / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_refined_skill_assembles(pbd_ctrl, prefix, tmp_path):
    lfo = tmp_path / "skill.json"
    learn.learn(learn.read_demo_dir(str(REPO / "data" / "demos"))).save(str(lfo))
    lines = []
    r = load("demo_teach").run_refinement(pbd_ctrl, lfo, tmp_path, prefix, speed_pass=False, report=lines.append)
    print("\n".join(lines))
    assert 1 <= r["cycles"] <= 12 and r["passes"] <= 8
    e0, e1 = r["insertion_errors"]["lfo"], r["insertion_errors"]["refined"]
    assert e1["relative"][0] < e0["relative"][0] and e1["relative"][1] < e0["relative"][1]
    assert r["relative_insertion_success"] and r["success"]
    assert max(r["reencode_ms"]) < 50.0
    sk = json.loads((tmp_path / "refined_skill.json").read_text())
    assert sk["refinement"]["cycles"] == r["cycles"] and sk["initial_configuration"]["posture"]
    assert all(os.path.exists(f) for f in r["figures"])
