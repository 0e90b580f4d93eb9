"""`make demo` v2 step: play the skill learned from the embedded demonstrations.

Takes the skill file written by ``pbd-learn demo`` (``out/skill.json``: learning from
observation only, no refinement yet), moves the robot (tubes in hand) to the skill's start
pose under Cartesian impedance, then plays the skill in ``pbd-ctrl`` mode ``dmp`` (the
learned SS-DMP through the bi-manual impedance law, eq. 28-32, and the skill's gripper
events) and reports what happens against the plant's ground truth: twice, once stopped at
the end of the learned relative insertion (is B in A? misalignment, contact forces) and
once for the whole skill (release, seat on the pedestal).

The learned skill is centimetres and tens of degrees off at the insertion points (the
tracker sees only a 4-dof human arm), so the relative peg-in-hole is not expected to succeed:
that is what kinesthetic refinement fixes. The script exits 0 when the playback ran, whatever
the assembly outcome (it reports it).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys

import numpy as np

from pbd import dmp, dualarm

ROOT = pathlib.Path(__file__).resolve().parent.parent
# the null space follows the skill's joint path (initial_configuration.posture) more tightly
# than the controller's default pull: the learned path passes close to a wrist limit
PLAYBACK_GAINS = {"k_posture": 6.0}


def fmt(v) -> str:
    return "[" + ", ".join(f"{float(x):.6f}" for x in v) + "]"


def start_pose(model: dmp.BimanualDmp):
    """Arm TCP poses at the start of the learned movement (inverse of eq. 1-5)."""
    _, pa, qa, pr, qr = model.rollout(0.001, np.zeros(0))
    return dualarm.arms_from_absolute_relative(pa[0], qa[0], pr[0], qr[0])


def play(a, skill_path: pathlib.Path, skill: dict, model, out: pathlib.Path, tag: str, play_time: float,
         gains: dict | None = None):
    """Runs pbd-ctrl with the plant for the move to the start pose plus `play_time` seconds of
    playback (`gains`: a `[gains]` table, e.g. the playback stiffness); returns the controller
    summary and the plant's ground truth at the end. Raises `RuntimeError` with pbd-ctrl's
    output when the playback did not run."""
    p1, q1, p2, q2 = start_pose(model)
    posture = skill["initial_configuration"]["q"]
    duration = a.move_time + 0.5 + play_time
    plant_json = out / f"skill_{tag}_plant.json"
    plant_json.unlink(missing_ok=True)
    prefix = f"{a.prefix}-{tag}"
    scenario = out / f"skill_{tag}_scenario.toml"
    scenario.write_text("\n".join([
        'mode = "script"',
        'after_script = "dmp"',  # the skill starts on the tick the script ends, in every run
        "[plant]",
        f"duration = {duration:.4f}",
        f'args = ["--json", "{plant_json}"]',
        f'prefix = "{prefix}"',
        "[log]",
        f'path = "{out / f"skill_{tag}.mcap"}"',
        "[dmp]",
        f'path = "{skill_path}"',  # pbd-ctrl plays the skill file's DMP and gripper events
        "nu = 1.0",
        *(["[gains]"] + [f"{k} = {v}" for k, v in gains.items()] if gains else []),
        "[payload]",
        "left_mass = 0.15",
        "right_mass = 0.12",
        "[[script]]",
        'name = "to the skill start"',
        f"duration = {a.move_time}",
        f"left_pos = {fmt(p1)}",
        f"left_quat = {fmt(q1)}",
        f"right_pos = {fmt(p2)}",
        f"right_quat = {fmt(q2)}",
        f"posture = {fmt(posture)}",
        "gripper = [1, 1]",
        "[[script]]",
        'name = "settle"',
        "duration = 0.5",
    ]) + "\n")
    run = subprocess.Popen([a.binary, "run", "--config", str(scenario)], cwd=ROOT,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        stdout, _ = run.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        run.kill()
        stdout, _ = run.communicate()
    summary = next((json.loads(x)["pbd_ctrl"] for x in stdout.splitlines() if x.startswith('{"pbd_ctrl"')), None)
    if summary is None or not plant_json.exists():
        raise RuntimeError(stdout)
    return summary, json.loads(plant_json.read_text())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--skill", default=str(ROOT / "out" / "skill.json"))
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "pbd-ctrl"))
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--prefix", default=f"pbd/skill-{os.getpid()}")
    ap.add_argument("--move-time", type=float, default=3.0, help="seconds to reach the skill's start pose")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out)
    out.mkdir(exist_ok=True)

    skill_path = pathlib.Path(a.skill).resolve()
    skill = json.loads(skill_path.read_text())
    model = dmp.BimanualDmp.from_json(json.dumps(skill["dmp"]))
    t_insert = next(sg["t_end"] for sg in skill["segments"] if sg["label"] == "relative insertion")

    try:
        # 1. up to the end of the learned relative insertion: is B in A?
        first = play(a, skill_path, skill, model, out, "insertion", t_insert + 0.3, PLAYBACK_GAINS)
        # 2. the whole skill, with its gripper events (release)
        whole = play(a, skill_path, skill, model, out, "full", model.tau + 1.0, PLAYBACK_GAINS)
    except RuntimeError as e:
        print(e)
        print("skill: playback did not run (see the output above)")
        return 1
    summary, gt = first
    ins = gt["insertion"]
    print(f"skill: played the learned DMP to the end of its relative insertion (t = {t_insert:.2f} s of "
          f"{model.tau:.2f} s): faults {summary['faults']}, TCP tracking error rms {summary['tracking_rms_mm']:.1f} mm, "
          f"max {summary['tracking_max_mm']:.1f} mm")
    print(f"skill: relative insertion depth ratio {ins['depth_ratio']:.2f} along A's axis (success needs 0.90; "
          f"negative: B's tip is still outside A's mouth), misalignment {ins['misalignment_deg']:.1f} deg (<= 2), "
          f"peak contact forces {gt['peak_contact_force']}")
    verdict = "succeeded" if ins["success"] else "failed, as expected before refinement"
    print(f"skill: the LfO-only skill's relative peg-in-hole {verdict}")

    summary, gt = whole
    seat, lim = gt["seat"], gt["limits"]
    print(f"skill: whole skill with its gripper events: {summary['ticks']} ticks, faults {summary['faults']}; "
          f"seat on the pedestal {seat['success']} (height error {seat['height_error'] * 1e3:.1f} mm); "
          f"joint violations {lim['joint_violations']}, torque violations {lim['torque_violations']}  "
          f"(log: {out / 'skill_full.mcap'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
