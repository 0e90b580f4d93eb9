"""End to end (what `make demo` shows, checked): the skill learned from the embedded
demonstrations fails its relative insertion; the simulated teacher refines it in teach mode
(at most 3 passes per insertion) and then sweeps it once at the pace they want (the speed
pass); the refined skill, played autonomously, assembles the tubes and places them by the
ground-truth criteria (relative depth >= 90 % within 2 deg, seated within 3 mm, no joint or
torque limit exceeded), and its learned nu(x) plays it faster than it was demonstrated."""

from __future__ import annotations

import importlib.util
import json
import os
import pathlib

import numpy as np
import pytest

learn = pytest.importorskip("pbd.learn")
dmp = pytest.importorskip("pbd.dmp")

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
    r = load("demo_teach").run_refinement(pbd_ctrl, lfo, tmp_path, prefix, report=lines.append)
    print("\n".join(lines))
    assert 1 <= r["cycles"] <= 12 and r["passes"] <= 8
    e0, e1 = r["insertion_errors"]["lfo"], r["insertion_errors"]["refined"]
    assert e1["relative"][0] < e0["relative"][0] and e1["relative"][1] < e0["relative"][1]
    assert r["relative_insertion_success"] and r["success"]
    assert max(r["reencode_ms"]) < 50.0
    sk = json.loads((tmp_path / "refined_skill.json").read_text())
    # the speed pass counts its direction changes too (its zeta = 0 blends nothing)
    assert sk["refinement"]["cycles"] >= r["cycles"] and sk["initial_configuration"]["posture"]
    # time to the release at the learned speed (eq. 10 with nu(x): dx/dt = -alpha_x x nu / tau,
    # nu clamped to [0.2, 3]: the learned signal itself, without play mode's floor nu_min) against
    # the demonstration's own time there
    nu = dmp.PhaseSignal.from_json(json.dumps(sk["refinement"]["nu"]))
    tau, alpha_x = sk["dmp"]["tau"], sk["dmp"]["settings"]["alpha_x"]
    release = next(g["x"] for g in sk["gripper"] if g["action"] == "open")
    xs = np.geomspace(1.0, release, 2000)
    rate = alpha_x * xs * np.clip(np.ravel(nu.eval_many(xs)), 0.2, 3.0) / tau
    played = float(np.sum(np.diff(-xs) / (0.5 * (rate[1:] + rate[:-1]))))
    demonstrated = tau / alpha_x * np.log(1.0 / release)
    assert played < 0.9 * demonstrated, (played, demonstrated)
    assert all(os.path.exists(f) for f in r["figures"])
