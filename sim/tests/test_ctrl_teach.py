"""pbd-ctrl against the MuJoCo plant: the Cartesian impedance is the commanded spring in N/m
(docs/architecture.md section 3), and a short teach session with the simulated operator
(turns, blends, hand-overs, the refined skill written, bad requests refused)."""

from __future__ import annotations

import json
import os
import subprocess
import time

import mujoco
import numpy as np
import pytest

from pbd_sim.operator import TruthPath
from pbd_sim.plant import Plant, PlantConfig

pbd_log = pytest.importorskip("pbd.log")
learn = pytest.importorskip("pbd.learn")

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PAYLOAD = "[payload]\nleft_mass = 0.15\nleft_com = [0.04, 0.0, 0.0]\nright_mass = 0.12\nright_com = [0.04, 0.0, 0.0]\n"
K_POS = 500.0
F = 5.0  # N per hand


def run_ctrl(pbd_ctrl, args, timeout=240):
    p = subprocess.run([pbd_ctrl, "run", *args], cwd=REPO, capture_output=True, text=True, timeout=timeout)
    line = next((x for x in p.stdout.splitlines() if x.startswith('{"pbd_ctrl"')), None)
    assert line is not None, f"exit {p.returncode}\nstdout:{p.stdout}\nstderr:{p.stderr}"
    return p, json.loads(line)["pbd_ctrl"]


def start_pose():
    """TCP positions and TCP -> wrist-link COM lever arms at the plant's start pose (the
    operator's force acts at the COM)."""
    plant = Plant(PlantConfig())
    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)
    tcp = {a: d.xpos[plant.tcp_body[a]].copy() for a in ("left", "right")}
    return tcp, {a: d.xipos[plant.wrist_body[a]] - tcp[a] for a in ("left", "right")}


PUSHES = [("absolute", axis) for axis in range(3)] + [("relative", axis) for axis in range(3)]


def test_cartesian_stiffness_is_the_commanded_spring(pbd_ctrl, prefix, tmp_path):
    """Pushes of 5 N per hand at the TCPs (the moment of the push about the TCP cancelled),
    both hands the same way (absolute, F_a = 10 N) or opposite (relative, F_r = 5 N), along x,
    y, z: the deflection is F / K within 10 % along the push and under 10 % across it."""
    tcp, lever = start_pose()
    p_a = (tcp["left"] + tcp["right"]) / 2
    period, push = 4.0, 2.0
    segments = []
    windows = []
    for i, (task, axis) in enumerate(PUSHES):
        t0 = 1.0 + period * i
        f = np.zeros(3)
        f[axis] = F
        for arm, sign in (("left", 1.0 if task == "absolute" else -1.0), ("right", 1.0)):
            force = sign * f
            # opposite forces on two hands apart are a couple: cancel it at each TCP so the
            # extended wrench is the pure relative force (F_a = M_a = M_r = 0)
            m_tcp = -np.cross(tcp[arm] - p_a, force) if task == "relative" else np.zeros(3)
            moment = m_tcp - np.cross(lever[arm], force)  # the force acts at the wrist COM
            segments.append({"t0": t0, "t1": t0 + push, "arm": arm, "wrench": [*force, *moment], "ramp": 0.2})
        windows.append((t0 - 0.3, t0, t0 + push - 0.5, t0 + push - 0.25))  # before the ramp down
    profile = tmp_path / "push.json"
    profile.write_text(json.dumps({"segments": segments}))
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'mode = "cartesian"\n[gains]\nk_pos = {K_POS}\nk_rot = 100.0\n' + PAYLOAD)
    log = tmp_path / "c.mcap"
    _, s = run_ctrl(pbd_ctrl, ["--config", str(cfg), "--duration", str(1.0 + period * len(PUSHES)), "--prefix", prefix,
                               "--log", str(log), "--plant-arg", "--operator", "--plant-arg", str(profile)])
    assert s["faults"] == 0
    ref = pbd_log.read_mcap(str(log))["/pbd/reference"]
    t = ref["sim_time"]
    pl, pr = ref["tcp_left"], ref["tcp_right"]
    worst_along, worst_across = 0.0, 0.0
    for (task, axis), (a0, a1, b0, b1) in zip(PUSHES, windows):
        before = (t >= a0) & (t < a1)
        pushed = (t >= b0) & (t < b1)
        coord = (lambda sel: (pl[sel] + pr[sel]).mean(0) / 2) if task == "absolute" else (lambda sel: (pr[sel] - pl[sel]).mean(0))
        d = coord(pushed) - coord(before)
        expected = (2 * F if task == "absolute" else F) / K_POS
        along = d[axis] / expected
        across = np.delete(d, axis)
        print(f"{task} push along {'xyz'[axis]}: deflection {d * 1e3} mm, F/K {expected * 1e3:.1f} mm, ratio {along:.3f}")
        worst_along = max(worst_along, abs(along - 1.0))
        worst_across = max(worst_across, np.abs(across).max() / expected)
    assert worst_along <= 0.10, worst_along
    assert worst_across <= 0.10, worst_across


@pytest.fixture(scope="module")
def lfo_skill(tmp_path_factory):
    path = tmp_path_factory.mktemp("skill") / "skill.json"
    learn.learn(learn.read_demo_dir(os.path.join(REPO, "data", "demos"))).save(str(path))
    return path


def truth_path(tmp_path):
    path = tmp_path / "truth.json"
    TruthPath.from_canonical(learn.generate(2026, 5).canonical(100.0)).save(str(path))
    return path


def ctl(pbd_ctrl, prefix, *req):
    p = subprocess.run([pbd_ctrl, "ctl", "--prefix", prefix, *req], capture_output=True, text=True, timeout=20)
    return p.returncode, (json.loads(p.stdout) if p.stdout.startswith("{") else {}), p.stderr


def test_teach_session_turns_blends_and_saves(pbd_ctrl, prefix, tmp_path, lfo_skill):
    """The simulated operator pushes along the approach, back, and forward again: the phase
    follows the push both ways, each turn is a cycle whose re-encoded DMP takes over, the
    refined skill is written on stop with its refinement slots; a save to an unwritable path is
    refused while the loop keeps running."""
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps([
        {"action": "pause", "duration": 3.6},
        {"action": "advance", "to": 1.3, "speed": 1.0},
        {"action": "retreat", "to": 0.9, "speed": 0.8},
        {"action": "advance", "to": 1.5, "speed": 1.0},
        {"action": "pause", "duration": 0.5},
    ]))
    refined = tmp_path / "refined.json"
    cfg = tmp_path / "t.toml"
    cfg.write_text(f'mode = "teach"\n[teach]\nskill = "{lfo_skill}"\nsave_path = "{refined}"\n' + PAYLOAD)
    log = tmp_path / "t.mcap"
    plant_json = tmp_path / "plant.json"
    args = ["--config", str(cfg), "--duration", "25", "--prefix", prefix, "--log", str(log)]
    for a in ("--teach-plan", str(plan), "--truth-path", str(truth_path(tmp_path)), "--stop-when-done",
              "--json", str(plant_json)):
        args += ["--plant-arg", a]
    run = subprocess.Popen([pbd_ctrl, "run", *args], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # while it runs: a save-skill to an unwritable path is refused (the loop goes on)
    refused = None
    deadline = time.monotonic() + 60
    while refused is None and time.monotonic() < deadline and run.poll() is None:
        if ctl(pbd_ctrl, prefix, "status")[1].get("mode") == "teach":  # the loop runs in teach mode
            refused = ctl(pbd_ctrl, prefix, "save-skill", "/proc/no-such-dir/x.json")
            no_dmp = ctl(pbd_ctrl, prefix, "mode", "dmp")  # nothing to play: refused, teach goes on
        time.sleep(0.05)
    out, err = run.communicate(timeout=240)
    assert refused is not None, err
    assert refused[0] == 1 and not refused[1]["ok"] and refused[1]["error"] == "bad-file" and "/proc/no-such-dir" in refused[1]["reason"]
    assert no_dmp[0] == 1 and not no_dmp[1]["ok"] and no_dmp[1]["error"] == "not-available" and no_dmp[1]["mode"] == "teach"
    s = json.loads(next(x for x in out.splitlines() if x.startswith('{"pbd_ctrl"')))["pbd_ctrl"]
    teach = s["teach"]
    print("teach summary", teach)
    assert s["faults"] == 0
    assert teach["cycles"] >= 2 and teach["handovers"] == teach["cycles"] and teach["dropped"] == 0
    assert teach["saved"]["ok"] and refined.exists()
    skill = json.loads(refined.read_text())
    assert skill["refinement"]["cycles"] == teach["cycles"]
    assert skill["refinement"]["nu"] is not None and skill["refinement"]["stiffness"] is not None
    d = pbd_log.read_mcap(str(log))
    ref, ev = d["/pbd/reference"], d["/pbd/events"]
    nu, phase = ref["nu"], ref["phase"]
    assert nu.max() > 0.3 and nu.min() < -0.2, (nu.max(), nu.min())
    assert phase.min() < 0.9  # it moved along the path
    kinds = ev["kind"].tolist()
    assert kinds.count(40) == teach["cycles"] and kinds.count(41) == teach["cycles"]
    handover_ms = ev["value"][ev["kind"] == 41]
    print("re-encode ms", handover_ms)
    assert np.all(handover_ms < 50.0)
    op = json.loads(plant_json.read_text())["operator"]
    assert max(op["peak_force"]) <= 40.0 + 1e-9 and max(op["peak_moment"]) <= 10.0 + 1e-9


def test_teach_needs_a_skill(pbd_ctrl, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('mode = "teach"\n')
    p = subprocess.run([pbd_ctrl, "run", "--config", str(cfg)], cwd=REPO, capture_output=True, text=True, timeout=30)
    assert p.returncode != 0 and "teach.skill" in p.stderr and "panicked" not in p.stderr
    cfg.write_text('mode = "teach"\n[teach]\nskill = "/no/such/skill.json"\n')
    p = subprocess.run([pbd_ctrl, "run", "--config", str(cfg)], cwd=REPO, capture_output=True, text=True, timeout=30)
    assert p.returncode != 0 and "/no/such/skill.json" in p.stderr and "panicked" not in p.stderr
