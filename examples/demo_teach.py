"""Kinesthetic refinement (paper section III) of the LfO skill with the simulated teacher.

Writes the truth path (ground-truth TCP poses of the task, ``pbd.learn.generate(2026,
5).canonical(100)``), the operator plan and the scenario under ``--out``, runs ``pbd-ctrl`` in
teach mode with the MuJoCo plant and the simulated operator (``pbd_sim.operator``), prints a
table per pass (refinement cycles, ground truth of B's tip against A's axis at the end of the
pass), the path error of the skill at both insertion points before and after refinement
(per-arm TCP poses against the truth path at s = 4.0 and s = 8.4), and an autonomous playback of the
refined skill in mode ``dmp`` (as ``examples/demo_skill.py``) with the insertion and seat
outcome by ground truth. Exits 0 when everything ran, whatever the assembly outcome.

Then the speed-learning pass (paper section III, last paragraph): a second session on the
refined skill in which the teacher pushes the robot once from the start past the absolute
insertion, fast in free space and at 1.5 times the demonstration's pace at both insertions,
along the path just taught; each sample's speed becomes the skill's nu(x) (eq. 16). It is a
second session because the snap-fit latch makes the relative insertion irreversible (the
first session cannot go back to the start). ``--no-speed-pass`` leaves nu(x) as the
refinement session's forward strokes recorded it (slow: the teacher corrects at half speed).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np

from pbd import dmp, dualarm, learn, quat

ROOT = pathlib.Path(__file__).resolve().parent.parent
S_REL, S_ABS = 4.0, 8.4  # truth path's insertion points (ends of the two insertion segments)

# the operator's settings: integral correction (a person keeps pushing until it looks right)
OPERATOR = {"k_ri": 100.0, "k_ci": 4000.0, "yield_weight": 1.0}
# teach mode: the controller's defaults (k_rot 20 N m/rad per hand: 10 N m turns a hand by
# ~29 deg, enough for the ~20 deg of the LfO skill at the relative insertion; lower k_rot made
# the direction detection chatter, see the report)
TEACH: dict = {}
#: `run_refinement(..., refine_teach=CATCH_UP_AFTER_LATCH)`: the teaching session's own settings
#: (none by default). They let the phase catch up with hands the path cannot follow after a
#: latch made ahead of it (bench/refinement.py 1.94 -> 1.38 mm), but on the embedded
#: demonstrations' skill the sweeps after it then stall in a transport bent where the teacher
#: pushed the robot ahead of the phase (docs/teaching.md, the catch-up after the latch), so it
#: is opt-in
CATCH_UP_AFTER_LATCH = {"catch_up_s": 0.3, "catch_up_window_s": 2.0, "catch_up_across": 0.3,
                        "catch_up_before_absolute_insertion": True}
# autonomous playback of the refined skill: the paper's target stiffness kappa = 1000 N/m (section
# V); once the tubes are latched the two hands hold one rigid part, and a stiffer relative task
# (the 4000 N/m default) fights the weld loop of grasp, grasp and latch
PLAYBACK_GAINS = {"k_pos": 1000.0, "k_rot": 60.0, "k_posture": 6.0}


def refinement_plan(b) -> dict:
    """Relative insertion: pass 1 advance (correction on from s = 1.0, well before the mouth;
    stops at s = 3.5, short of the latch), pass 2 retreat, pass 3 advance through the insertion,
    the transport and the absolute insertion (its pass 1); absolute insertion passes 2 and 3
    (the saved skill blends the last stroke, no pull back needed)."""
    return {"steps": [
        {"action": "pause", "duration": 3.7},  # approach_s (3 s) + 0.5 s settle
        {"action": "advance", "to": 1.0, "speed": 1.0, "correct": False},
        {"action": "advance", "to": 3.5, "speed": 0.5, "correct": True},
        {"action": "retreat", "to": 2.4, "speed": 0.5, "correct": True},
        {"action": "advance", "to": b[3], "correct": True,
         "speed_profile": [[2.4, 0.5], [b[1], 0.5], [b[1] + 0.3, 1.5], [b[2] - 0.2, 1.5], [b[2], 0.5], [b[3], 0.5]]},
        {"action": "retreat", "to": 7.2, "speed": 0.5, "correct": True},
        {"action": "advance", "to": b[3], "speed": 0.5, "correct": True},
        {"action": "pause", "duration": 0.5},
    ], "config": OPERATOR}


# the speed pass and the contact pass after it, two sweeps alike: the refined path stays as it
# is (zeta = 0 and zeta_joined = 0: a sweep may not latch the parts where the plan says they are
# joined), the robot holds it stiffer than while correcting (per hand 2000 N/m, i.e.
# K_a = 4000 and K_r = 1000 N/m, and 60 N m/rad, the playback's rotational stiffness: at the
# teaching stiffness the pushes along the path twisted the hands 16 deg off at A's mouth and
# the insertion jammed; at 1000 N/m per hand the push of up to 30 N that nu = 3 takes (eq. 18)
# held the hands 35-47 mm ahead of the path, B met A's rim early and the teacher went back and
# forth at the mouth for 20 s, docs/teaching.md), and the teacher may ask for up to 3 times the
# demonstration's speed
SWEEP_TEACH = {"zeta": 0.0, "zeta_joined": 0.0, "nu_max": 3.0, "k_pos": 2000.0, "k_rot": 60.0}
#: the speed pass records nu(x) alone; its phase catches up with hands pushed ahead of it (past
#: a corner of the path, or a latch made ahead of the phase)
SPEED_TEACH = {**SWEEP_TEACH, "catch_up_s": 0.3, "record_contact": False}
#: the contact pass records the forces and the stiffness alone, without the catch-up (the
#: stiffness recorded with it played 0.96 of 100 trials, docs/teaching.md)
CONTACT_TEACH = {**SWEEP_TEACH, "record_nu": False}
#: how far past the end of the absolute insertion the speed pass goes [s of the path]
SPEED_PAST_END = 0.3
#: the pace the teacher asks for in the speed pass, in free space and at both insertions
#: [times the demonstration's] (2 at the insertions plays the embedded skill 0.2 s faster, but
#: one scene of the 100 trials then fails; docs/teaching.md)
SPEED_PACE = (3.0, 1.5)


def speed_plan(b) -> dict:
    """One sweep from the start to just past the end of the absolute insertion (so the
    teacher is still at pace there) along the path just taught, at ``SPEED_PACE``; nu(x), the
    wrenches and the environment stiffness are recorded. No guiding across the path
    (``correct`` off): the path is taught, and a guiding push towards a pose ahead of the robot
    drags the parts ahead of the phase (the phase then stalls at the latch). ``b``: the ends
    of the refined skill's segments (its nominal time, see ``skill_path``)."""
    fast, insert = SPEED_PACE
    profile = [[0.0, fast], [b[0] - 0.5, fast], [b[0] - 0.1, insert], [b[1], insert], [b[1] + 0.3, fast],
               [b[2] - 0.4, fast], [b[2], insert], [b[3] + SPEED_PAST_END, insert]]
    return {"steps": [
        {"action": "pause", "duration": 3.7},
        {"action": "advance", "to": b[3] + SPEED_PAST_END, "correct": False, "timeout": 25.0, "speed_profile": profile,
         "stall_end": b[3]},
        {"action": "pause", "duration": 0.3},
    ], "config": OPERATOR}


def skill_path(skill: pathlib.Path, out: pathlib.Path, name: str) -> dict:
    """The TCP poses along a skill's DMP over its nominal time, as an operator truth path: for
    the speed pass the teacher pushes along the path they have just taught (a person knows
    it), not along the task's ground truth the refinement converged towards."""
    sk = json.loads(skill.read_text())
    model = dmp.BimanualDmp.from_json(json.dumps(sk["dmp"]))
    dt = 0.01
    _, pa, qa, pr, qr = model.rollout(dt, np.ones(int(round(model.tau / dt))))
    arms = [dualarm.arms_from_absolute_relative(pa[k], qa[k], pr[k], qr[k]) for k in range(len(pa))]
    ends = [sg["t_end"] for sg in sk["segments"]][:4]
    path = {"t": [k * dt for k in range(len(pa))], "p1": [a[0].tolist() for a in arms],
            "q1": [a[1].tolist() for a in arms], "p2": [a[2].tolist() for a in arms],
            "q2": [a[3].tolist() for a in arms], "boundaries": ends}
    (out / name).write_text(json.dumps(path))
    return path


def write_truth(out: pathlib.Path) -> dict:
    c = learn.generate(2026, 5).canonical(100.0)
    truth = {"t": c["times"].tolist(), "p1": c["p1"].tolist(), "q1": c["q1"].tolist(),
             "p2": c["p2"].tolist(), "q2": c["q2"].tolist(), "boundaries": [float(x) for x in c["boundaries"]]}
    (out / "truth_path.json").write_text(json.dumps(truth))
    return truth


def teach_session(a, out: pathlib.Path, tag: str, skill: pathlib.Path, plan: dict, duration: float,
                  truth: str = "truth_path.json", teach: dict | None = None):
    plan_path, plant_json = out / f"{tag}_plan.json", out / f"{tag}_plant.json"
    plan_path.write_text(json.dumps(plan))
    plant_json.unlink(missing_ok=True)
    saved = out / f"{tag}_skill.json"
    lines = [
        'mode = "teach"', "[plant]", f"duration = {duration}",
        f'args = ["--json", "{plant_json}", "--teach-plan", "{plan_path}", "--truth-path", '
        f'"{out / truth}", "--stop-when-done"]',
        f'prefix = "{a.prefix}-{tag}"', "[log]", f'path = "{out / f"{tag}.mcap"}"',
        "[payload]", "left_mass = 0.15", "left_com = [0.04, 0.0, 0.0]", "right_mass = 0.12",
        "right_com = [0.04, 0.0, 0.0]", "[teach]", f'skill = "{skill}"', f'save_path = "{saved}"',
    ] + [f"{k} = {json.dumps(v)}" for k, v in {**TEACH, **(teach or {})}.items()]
    scenario = out / f"{tag}_scenario.toml"
    scenario.write_text("\n".join(lines) + "\n")
    p = subprocess.run([a.binary, "run", "--config", str(scenario)], cwd=ROOT, capture_output=True, text=True,
                       timeout=1200)
    summary = next((json.loads(x)["pbd_ctrl"] for x in p.stdout.splitlines() if x.startswith('{"pbd_ctrl"')), None)
    if summary is None or not plant_json.exists() or not saved.exists():
        raise RuntimeError(p.stdout[-3000:] + p.stderr[-3000:])
    return summary, json.loads(plant_json.read_text()), saved


def turn_times(mcap: pathlib.Path) -> np.ndarray:
    from pbd import log
    ev = log.read_mcap(str(mcap)).get("/pbd/events", {})
    if not ev:
        return np.zeros(0)
    kind, t = np.asarray(ev["kind"]), np.asarray(ev["sim_time"])
    return t[kind == 40]


def rot_deg(qa, qb) -> float:
    d = abs(float(np.dot(qa, qb)) / (np.linalg.norm(qa) * np.linalg.norm(qb)))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def relative_pose(p1, q1, p2, q2):
    """B's TCP in A's TCP frame: position and orientation."""
    c1 = quat.conj(np.asarray(q1, float))
    return quat.rotate(c1, np.asarray(p2, float) - np.asarray(p1, float)), quat.mul(c1, np.asarray(q2, float))


def skill_arms(skill_path: pathlib.Path) -> list:
    """Both arms' poses along the skill's DMP at the nominal speed, every 2 ms."""
    model = dmp.BimanualDmp.from_json(json.dumps(json.loads(skill_path.read_text())["dmp"]))
    n = int(round(model.tau / 0.002))
    _, pa, qa, pr, qr = model.rollout(0.002, np.ones(n))
    return [dualarm.arms_from_absolute_relative(pa[k], qa[k], pr[k], qr[k]) for k in range(len(pa))]


def insertion_errors(skill_path: pathlib.Path, truth: dict) -> dict:
    """Path error of the skill's DMP at the task's two insertion points (the truth path at
    s = 4.0 and 8.4), in the coordinates each insertion is about, at the point of the skill's
    path nearest to it (refinement moves the path in time too): relative insertion, B's TCP in
    A's TCP frame (position mm, orientation deg); absolute insertion, A's TCP (the left hand's,
    it places the joined tube) in the world. {name: (mm, deg)}."""
    arms = skill_arms(skill_path)
    t = np.asarray(truth["t"])
    res = {}
    for name, s in (("relative", S_REL), ("absolute", S_ABS)):
        j = int(np.argmin(np.abs(t - s)))
        P1, Q1, P2, Q2 = (np.asarray(truth[f][j]) for f in ("p1", "q1", "p2", "q2"))
        if name == "relative":
            tp, tq = relative_pose(P1, Q1, P2, Q2)
            rel = [relative_pose(*a) for a in arms]
            k = int(np.argmin([np.linalg.norm(r[0] - tp) for r in rel]))
            res[name] = (np.linalg.norm(rel[k][0] - tp) * 1e3, rot_deg(rel[k][1], tq))
        else:
            k = int(np.argmin([np.linalg.norm(a[0] - P1) for a in arms]))
            res[name] = (np.linalg.norm(arms[k][0] - P1) * 1e3, rot_deg(arms[k][1], Q1))
    return res


def mouth_error(skill_path: pathlib.Path, truth: dict, depth: float) -> tuple[float, float]:
    """B's pose in A's TCP frame as B enters A's mouth, against the skill's path: the truth's
    last instant before s = S_REL at which B's remaining travel to its pose there is the
    insertion `depth`, and the nearest point of the skill's path up to its point nearest that
    end pose. (mm, deg). The relative insertion point's nearest point lies where the parts are
    joined (docs/teaching.md, the joined parts); this is the stroke into the mouth."""
    t = np.asarray(truth["t"])
    poses = [relative_pose(*(truth[f][j] for f in ("p1", "q1", "p2", "q2"))) for j in range(len(t))]
    j_end = int(np.argmin(np.abs(t - S_REL)))
    end = poses[j_end][0]
    j = max((i for i in range(j_end) if np.linalg.norm(poses[i][0] - end) >= depth), default=0)
    path = [relative_pose(*a) for a in skill_arms(skill_path)]
    k_end = int(np.argmin([np.linalg.norm(p - end) for p, _ in path]))
    k = int(np.argmin([np.linalg.norm(p - poses[j][0]) for p, _ in path[:k_end + 1]]))
    return float(np.linalg.norm(path[k][0] - poses[j][0]) * 1e3), rot_deg(path[k][1], poses[j][1])


def insertion_passes(log: list[dict], b) -> dict:
    """Passes per insertion: the operator's strokes (advance or retreat) that move through part
    of the insertion's segment (``b``: the segment ends of the truth path, in its time)."""
    def through(lo, hi):
        return sum(1 for r in log if r["action"] != "pause" and r["s_end"] is not None
                   and r["s_end"] != r["s_start"]
                   and min(r["s_start"], r["s_end"]) < hi and max(r["s_start"], r["s_end"]) > lo)
    return {"relative": through(b[0], b[1]), "absolute": through(b[2], b[3])}


def pass_table(plant: dict, turns: np.ndarray) -> list[str]:
    op = plant["operator"]
    tr = op.get("trace") or {}
    tt = np.asarray(tr.get("t", []))
    rows = [f"{'pass':>4} {'action':8} {'s from':>6} {'s to':>6} {'t start':>7} {'t end':>7} {'cycles':>6} "
            f"{'jams':>4} {'gave up':>7} {'depth mm':>8} {'radial mm':>9} {'misal deg':>9}"]
    n = 0
    for r in op["log"]:
        if r["action"] == "pause":
            continue
        n += 1
        cyc = int(np.sum(turns <= r["t_end"] + 1e-9)) if r["t_end"] is not None else 0
        depth = rad = mis = float("nan")
        if tt.size and r["t_end"] is not None:
            i = int(np.argmin(np.abs(tt - r["t_end"])))
            depth, rad, mis = tr["depth"][i] * 1e3, tr["radial"][i] * 1e3, tr["misalignment_deg"][i]
        rows.append(f"{n:>4} {r['action']:8} {r['s_start']:6.2f} {r['s_end']:6.2f} {r['t_start']:7.2f} "
                    f"{r['t_end']:7.2f} {cyc:>6} {r['jams']:>4} {str(r['gave_up']):>7} {depth:8.1f} {rad:9.1f} {mis:9.1f}")
    return rows


def load_demo_skill():
    spec = importlib.util.spec_from_file_location("demo_skill", ROOT / "examples" / "demo_skill.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class Args:
    """What the session helpers need (the CLI's options, or run_refinement's arguments)."""

    def __init__(self, binary: str, prefix: str, move_time: float = 3.0):
        self.binary, self.prefix, self.move_time = binary, prefix, move_time


def reencode_ms(mcap: pathlib.Path) -> list[float]:
    from pbd import log
    ev = log.read_mcap(str(mcap)).get("/pbd/events", {})
    if not ev:
        return []
    kind, value = np.asarray(ev["kind"]), np.asarray(ev["value"])
    return value[kind == 41].tolist()


def figures(out: pathlib.Path, teach_mcap: pathlib.Path, speed_mcap: pathlib.Path | None, truth: dict,
            skill: pathlib.Path) -> list[str]:
    """The paper's Fig. 6 (nu of the speed-learning session, the learned nu(x) of `skill`, and
    the demonstrated vs taught speed) and Fig. 7 (relative forces and estimated relative
    stiffness along the relative insertion) from the logs; returns the files written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pbd import log
    written = []
    speed_mcap = speed_mcap if speed_mcap is not None and speed_mcap.exists() else teach_mcap
    if speed_mcap.exists():
        r = log.read_mcap(str(speed_mcap))["/pbd/reference"]
        moving = r["mode"] == 7
        t, x, nu = r["sim_time"][moving], r["phase"][moving], r["nu"][moving]
        fig, ax = plt.subplots(2, 1, figsize=(7, 5.5), constrained_layout=True)
        ax[0].plot(x, nu, lw=0.8, alpha=0.6, label="pushed (forward strokes become nu(x))")
        learned = json.loads(skill.read_text())["refinement"].get("nu")
        if learned:
            xs = np.linspace(1.0, float(np.min(x)) if len(x) else 0.05, 300)
            ax[0].plot(xs, dmp.PhaseSignal.from_json(json.dumps(learned)).eval_many(xs)[:, 0], lw=1.6,
                       label="learned nu(x) (eq. 16)")
        ax[0].legend(loc="upper right")
        ax[0].invert_xaxis()
        ax[0].set(xlabel="phase x (1 = start)", ylabel="speed scale nu", title="Fig. 6: speed profile taught")
        ax[0].grid(alpha=0.3)
        v = np.linalg.norm(np.diff(r["absolute_position"][moving], axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
        ax[1].plot(t[1:] - t[0], v * 1e3, lw=1.0, label="taught")
        tt = np.asarray(truth["t"])
        pa = (np.asarray(truth["p1"]) + np.asarray(truth["p2"])) / 2
        ax[1].plot(tt[1:], np.linalg.norm(np.diff(pa, axis=0), axis=1) / np.diff(tt) * 1e3, lw=1.0, label="demonstrated (nominal)")
        ax[1].set(xlabel="time [s]", ylabel="absolute speed [mm/s]")
        ax[1].legend()
        ax[1].grid(alpha=0.3)
        f = out / "fig6_speed.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        written.append(str(f))
    r = log.read_mcap(str(teach_mcap))["/pbd/reference"]
    on = (r["mode"] == 7) & (np.linalg.norm(r["f_measured"][:, 6:9], axis=1) > 0.5)
    if on.any():
        t = r["sim_time"]
        i0, i1 = np.nonzero(on)[0][[0, -1]]
        sl = slice(max(i0 - 400, 0), i1 + 400)
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5), constrained_layout=True)
        for k, name in enumerate("xyz"):
            ax[0].plot(t[sl], r["f_measured"][sl, 6 + k], lw=1.0, label=f"F_r,{name}")
            ax[1].plot(t[sl], r["sigma"][sl, 3 + k], lw=1.0, label=f"Sigma_r,{name}")
        ax[0].set(ylabel="relative force [N]", title="Fig. 7: relative forces and estimated stiffness, relative insertion")
        ax[1].set(xlabel="time [s]", ylabel="stiffness [N/m]")
        for a_ in ax:
            a_.legend(loc="upper left")
            a_.grid(alpha=0.3)
        f = out / "fig7_stiffness.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        written.append(str(f))
    return written


def run_refinement(binary: str, lfo: pathlib.Path, out: pathlib.Path, prefix: str, speed_pass: bool = True,
                   report=print, refine_teach: dict | None = None) -> dict:
    """The whole refinement of `lfo` (a skill file) with the simulated teacher: the teaching
    session, the speed pass, the autonomous playback of the refined skill (`refine_teach`:
    `[teach]` settings of the teaching session alone, e.g. `CATCH_UP_AFTER_LATCH`). Returns the
    figures (passes, cycles, simulated teaching time, success, path error at both insertion
    points, re-encode times, files)."""
    a = Args(binary, prefix)
    out.mkdir(parents=True, exist_ok=True)
    truth = write_truth(out)
    b = truth["boundaries"]
    summary, plant, refined = teach_session(a, out, "teach", lfo, refinement_plan(b), 150.0,
                                            teach=refine_teach or {})
    turns = turn_times(out / "teach.mcap")
    op = plant["operator"]
    per_insertion = insertion_passes(op["log"], b)
    res = {"cycles": summary["teach"]["cycles"], "passes": max(per_insertion.values()),
           "passes_per_insertion": per_insertion, "strokes": sum(1 for r in op["log"] if r["action"] != "pause"),
           "teach_time_s": plant["sim_time"], "jams": op["jams"], "reencode_ms": reencode_ms(out / "teach.mcap")}
    report(f"teach: refinement session: {plant['sim_time']:.1f} s simulated, {res['cycles']} cycles "
           f"({summary['teach']['handovers']} re-encoded DMPs taken over), operator passes {op['passes']}, jams "
           f"{op['jams']}, retries {op['retries']}, peak force {op['peak_force']} N, peak moment {op['peak_moment']} N m; "
           f"passes through the relative insertion {per_insertion['relative']}, the absolute {per_insertion['absolute']}")
    for row in pass_table(plant, turns):
        report("  " + row)
    ins = plant["insertion"]
    report(f"teach: at the end of the session (ground truth): depth ratio {ins['depth_ratio']:.2f}, misalignment "
           f"{ins['misalignment_deg']:.1f} deg, latched {plant['latched']}, seat {plant['seat']['success']}")
    final = refined
    speed_mcap = None
    if speed_pass:
        taught = skill_path(refined, out, "taught_path.json")
        plan = speed_plan(taught["boundaries"])
        # the speed pass records nu(x), then the contact pass the forces and the stiffness
        # (docs/teaching.md, "Choices and why")
        swept = {}
        for tag, teach in (("speed", SPEED_TEACH), ("contact", CONTACT_TEACH)):
            s2, p2, final = teach_session(a, out, tag, final, plan, 60.0, truth="taught_path.json", teach=teach)
            o2 = p2["operator"]
            sweep = [r for r in o2["log"] if r["action"] == "advance"] or o2["log"][-1:]
            r = {**sweep[-1], "s_start": sweep[0]["s_start"], "timed_out": any(x["timed_out"] for x in sweep),
                 "stalled": any(x["stalled"] for x in sweep)}
            swept[tag] = r
            res["teach_time_s"] += p2["sim_time"]
            res["reencode_ms"] += reencode_ms(out / f"{tag}.mcap")
            report(f"teach: {tag} pass on the refined skill: {p2['sim_time']:.1f} s simulated, progress "
                   f"{r['s_start']:.2f} -> {r['s_end']:.2f} (target {taught['boundaries'][3] + SPEED_PAST_END:.1f}), "
                   f"timed out {r['timed_out']}, ended on the seat's stall {r['stalled']}, direction changes "
                   f"{s2['teach']['cycles']} (zeta = 0: the path stays), latched {p2['latched']}, seat {p2['seat']['success']}")
        speed_mcap = out / "speed.mcap"
        r = swept["speed"]
        # through the absolute insertion, or short of it (where the rest keeps the refinement's nu)
        res["speed_pass"] = {"progress": round(r["s_end"], 2), "insertion_end": round(taught["boundaries"][3], 2),
                             "reached": r["s_end"] >= taught["boundaries"][3], "timed_out": r["timed_out"]}
    sk_final = json.loads(final.read_text())
    target = out / "refined_skill.json"
    if final != target:
        target.write_text(final.read_text())
    res["skill"] = str(target)
    report(f"teach: refined skill {target} (refinement cycles {sk_final['refinement'].get('cycles')}, "
           f"nu profile {'recorded' if sk_final['refinement'].get('nu') else 'none'})")
    e0, e1 = insertion_errors(lfo, truth), insertion_errors(target, truth)
    report("teach: path error against ground truth at the insertion points (relative: B in A's TCP frame; "
           "absolute: A's TCP in the world)")
    for name, s in (("relative", S_REL), ("absolute", S_ABS)):
        a0, a1 = e0[name], e1[name]
        report(f"  {name} insertion (s = {s}): LfO {a0[0]:5.1f} mm {a0[1]:5.1f} deg;  refined {a1[0]:5.1f} mm "
               f"{a1[1]:5.1f} deg")
    res["insertion_errors"] = {"lfo": e0, "refined": e1}
    res["insertion_path_error_mm"] = float(np.mean([e1[n][0] for n in e1]))
    ds = load_demo_skill()
    model = dmp.BimanualDmp.from_json(json.dumps(sk_final["dmp"]))
    t_ins = next(sg["t_end"] for sg in sk_final["segments"] if sg["label"] == "relative insertion")
    first, fgt = ds.play(a, target, sk_final, model, out, "refined_insertion", t_ins + 0.3, PLAYBACK_GAINS)
    whole, wgt = ds.play(a, target, sk_final, model, out, "refined_full", model.tau + 1.0, PLAYBACK_GAINS)
    i1 = fgt["insertion"]
    report(f"playback: refined skill to the end of its relative insertion: depth ratio {i1['depth_ratio']:.2f}, "
           f"misalignment {i1['misalignment_deg']:.1f} deg, success {i1['success']}, tracking rms "
           f"{first['tracking_rms_mm']:.1f} mm, peak contact {fgt['peak_contact_force']}")
    i2, seat, lim = wgt["insertion"], wgt["seat"], wgt["limits"]
    report(f"playback: whole refined skill: insertion success {i2['success']} (depth ratio {i2['depth_ratio']:.2f}, "
           f"misalignment {i2['misalignment_deg']:.1f} deg), latched {wgt['latched']}, seat success {seat['success']} "
           f"(height error {seat['height_error'] * 1e3:.1f} mm, lateral {seat['lateral_error'] * 1e3:.1f} mm), faults "
           f"{whole['faults']}")
    no_limits = lim["joint_violations"] == 0 and lim["torque_violations"] == 0
    res["relative_insertion_success"] = bool(i1["success"])
    res["success"] = bool(i2["success"] and seat["success"] and no_limits)
    res["figures"] = figures(out, out / "teach.mcap", speed_mcap, truth, target)
    report(f"teach: the refined skill {'assembles' if res['success'] else 'does not assemble yet'}; figures "
           f"{', '.join(res['figures'])}")
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "pbd-ctrl"))
    ap.add_argument("--skill", default=str(ROOT / "out" / "skill.json"))
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--prefix", default=f"pbd/teach-{os.getpid()}")
    ap.add_argument("--no-speed-pass", dest="speed_pass", action="store_false",
                    help="no speed sweep after the refinement session (its forward strokes give nu(x))")
    a = ap.parse_args(argv)
    binary = str((ROOT / a.binary).resolve()) if not os.path.isabs(a.binary) else a.binary
    try:
        run_refinement(binary, pathlib.Path(a.skill).resolve(), pathlib.Path(a.out).resolve(), a.prefix,
                       speed_pass=a.speed_pass)
    except (RuntimeError, subprocess.TimeoutExpired) as e:
        print(e)
        print("teach: a session or the playback did not run")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
