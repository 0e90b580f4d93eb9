"""Kinesthetic refinement benchmark (paper section III): the simulated teacher refines the LfO
skill of several demonstration sets, and the environment-stiffness estimator (eq. 25) is
checked against the calibration fixture's known springs.

    .venv/bin/python bench/refinement.py [--seeds 1 2 ...] [--binary target/release/pbd-ctrl]

1. **Fixture** (both documented settings, 2 and 20 kN/m): a short skill moves the right hand
   (tube B) towards the spring-loaded plate of the scene; the simulated operator pushes B's
   back end into the plate along world -y. The controller's estimate of the absolute stiffness
   along y (`sigma`, logged on `/pbd/reference`) is compared with the ground truth of the
   effective stiffness eq. 25 describes, from the plant's signals only (the plate's contact
   force over the true `p_a`): at each moment of the loading, the slope over the estimator's
   trailing window with its weights. That local stiffness is not constant along a press (it
   ranged 9.7-139 kN/m on the 20 kN/m plate): the left hand follows the coupled impedance
   (p_a is the mean of both hands), and contact and grasp compliances are in series with the
   spring (for a spring `k` on one hand while the other stands still it would be `2 k`). The
   secant over the whole loading and `2 k` are printed beside it. `stiffness_error` is the
   median relative error while the push loads the contact (from 30 % of the peak force until
   the force first reaches 95 % of it; a static press carries no slope information, the
   release is no loading; `error_vs_secant` compares the median estimate with the secant),
   `stiffness_settle_ms` the time from contact (measured force > 2 N) until the estimate stays
   within 10 % of the truth for the rest of the loading.
2. **Refinement** over the seeds: the LfO skill of each synthetic demonstration set, the
   teaching session of `examples/demo_teach.py`, the refined skill played autonomously;
   reports passes, cycles, teaching time (simulated), success, path error at both insertion
   points and the re-encode time, then a table of each seed's path error at the relative and
   the absolute insertion point, LfO and refined (`insertion_path_error_mm` is the mean of the
   refined pair over the seeds that assemble) and B's pose as it enters A's mouth
   (`demo_teach.mouth_error`: the stroke into the mouth, which the relative point's nearest
   point, in the joined stretch, does not see), with how far each seed's speed pass got (the
   sweep that teaches `nu(x)`; short of the absolute insertion's end the rest of `nu(x)` is
   the refinement's, docs/teaching.md).

3. **Overruns** (`--paced-runs`, 5 by default): the fixture's press at 2 kHz wall clock
   (`--paced`) with four turns on the way, each blended and re-encoded by the teaching worker
   while the loop runs; the loop's overruns in the 50 ms statistics windows that overlap a
   re-encode (turn to hand-over) against the other windows, summed over the sessions, and the
   re-encode times paced. `teach_overruns` is the median of the sessions' overruns.

Ends with one line:
`passes_to_success=<> cycles=<> teach_time_s=<> success_after_refinement=<k/n>
insertion_path_error_mm=<> reencode_ms_p99=<> teach_overruns=<> stiffness_error=<>
stiffness_settle_ms=<>`.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "sim"))

from pbd import dmp, dualarm, learn, log  # noqa: E402
from pbd_sim import scene  # noqa: E402
from pbd_sim.operator import TruthPath  # noqa: E402
from pbd_sim.plant import Plant, PlantConfig  # noqa: E402

PAYLOAD = ["[payload]", "left_mass = 0.15", "left_com = [0.04, 0.0, 0.0]", "right_mass = 0.12",
           "right_com = [0.04, 0.0, 0.0]"]
BACK_END = 0.06  # tube B sticks out this far behind the right TCP (the plant's default hold)
#: the stiffness estimator of the fixture runs (`[teach]` keys): one sample per 2 ticks, 100 ms
FIXTURE_ESTIMATOR = {"decimation": 2, "window": 100, "alpha_s": 0.98}
TICK_S = 0.0005  # the loop period of the fixture runs (the scenario default)
STATS_TICKS = 100  # loop-statistics window of the fixture runs (50 ms)
TEACH_TURN, DMP_HANDOVER = 40, 41  # event kinds (docs/teaching.md)


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def start_tcps():
    plant = Plant(PlantConfig())
    d = plant.data
    return {a: (d.xpos[plant.tcp_body[a]].copy(), d.xquat[plant.tcp_body[a]].copy()) for a in ("left", "right")}


def press_path(tcps, depth: float, rate: float = 100.0):
    """Both TCP poses along the press: the right hand (tube B) moves in front of the plate
    (minimum jerk, 1.5 s), then straight along the plate's axis (world -y, 1.5 s) to `depth`
    past the point where B's back end touches the face (negative: before it); the left hand
    stays."""
    (p1, q1), (p2, q2) = tcps["left"], tcps["right"]
    fx = scene.FIXTURE_DEFAULT
    touch_y = fx.face_point[1] + BACK_END
    front = np.array([fx.centre[0], touch_y + 0.05, fx.centre[2]])
    end = np.array([fx.centre[0], touch_y - depth, fx.centre[2]])
    t = np.arange(0.0, 3.0 + 0.5 / rate, 1.0 / rate)
    mj = lambda u: 10 * u**3 - 15 * u**4 + 6 * u**5  # noqa: E731
    s1 = mj(np.clip(t / 1.5, 0.0, 1.0))
    s2 = mj(np.clip((t - 1.5) / 1.5, 0.0, 1.0))
    P2 = p2 + np.outer(s1, front - p2) + np.outer(s2, end - front)
    n = len(t)
    return t, np.tile(p1, (n, 1)), np.tile(q1, (n, 1)), P2, np.tile(q2, (n, 1))


def calibration_skill(base_skill: pathlib.Path, out: pathlib.Path, tcps) -> pathlib.Path:
    """The LfO skill file with its DMP replaced by the move to just before the plate."""
    t, p1, q1, p2, q2 = press_path(tcps, -0.005)
    coop = [dualarm.absolute_relative(p1[k], q1[k], p2[k], q2[k]) for k in range(len(t))]
    pa, qa, pr, qr = (np.array([c[i] for c in coop]) for i in range(4))
    model = dmp.BimanualDmp.fit(t, pa, qa, pr, qr)
    sk = json.loads(base_skill.read_text())
    sk["dmp"] = json.loads(model.to_json())
    sk["gripper"] = []
    # the plan of the new DMP: one segment, the press (a skill's segments lie within its DMP)
    tau, alpha = sk["dmp"]["tau"], sk["dmp"]["settings"]["alpha_x"]
    sk["segments"] = [{"label": "press", "t_start": 0.0, "t_end": tau, "x_start": 1.0,
                       "x_end": float(np.exp(-alpha))}]
    path = out / "fixture_skill.json"
    path.write_text(json.dumps(sk))
    return path


def fixture_run(a, out: pathlib.Path, base_skill: pathlib.Path, k: float, paced_run: int | None = None) -> dict:
    paced = paced_run is not None
    tcps = start_tcps()
    skill = calibration_skill(base_skill, out, tcps)
    # the operator's picture of the task: the same press, 3 cm on into the plate
    t, p1, q1, p2, q2 = press_path(tcps, 0.03)
    truth = out / f"fixture_truth_{int(k)}.json"
    TruthPath(t, p1, q1, p2, q2).save(str(truth))
    name = f"{int(k)}_paced{paced_run}" if paced else f"{int(k)}"
    plan = out / f"fixture_plan_{name}.json"
    # paced: the operator also pushes back and forth on the way to the plate (four turns, each
    # blended and re-encoded by the worker while the loop runs at 2 kHz wall clock)
    strokes = [{"action": a_, "to": to, "speed": 1.0} for a_, to in
               (("advance", 1.0), ("retreat", 0.6), ("advance", 1.2), ("retreat", 0.8))] if paced else []
    plan.write_text(json.dumps([{"action": "pause", "duration": 3.6}, *strokes,
                                {"action": "advance", "to": float(t[-1]), "speed": 1.0, "timeout": 6.0},
                                {"action": "pause", "duration": 0.3}]))
    mcap = out / f"fixture_{name}.mcap"
    plant_json = out / f"fixture_plant_{name}.json"
    scenario = out / f"fixture_{name}.toml"
    scenario.write_text("\n".join([
        'mode = "teach"', "[plant]", "duration = 20.0",
        f'args = ["--json", "{plant_json}", "--teach-plan", "{plan}", "--truth-path", "{truth}", '
        f'"--stop-when-done", "--fixture-stiffness", "{k}", "--fixture-trace"]',
        f'prefix = "{a.prefix}-fixture-{name}"', "[loop]", f"stats_every_ticks = {STATS_TICKS}",
        "[log]", f'path = "{mcap}"', *PAYLOAD,
        "[teach]", f'skill = "{skill}"', *(f"{key} = {v}" for key, v in FIXTURE_ESTIMATOR.items())]) + "\n")
    p = subprocess.run([a.binary, "run", "--config", str(scenario), *(["--paced"] if paced else [])], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    summary = next((json.loads(x)["pbd_ctrl"] for x in p.stdout.splitlines() if x.startswith('{"pbd_ctrl"')), {})
    if paced:
        return {"k": k, "overruns": summary.get("overruns"), "ticks": summary.get("ticks"),
                "handovers": (summary.get("teach") or {}).get("handovers"), **overrun_attribution(mcap)}
    if not plant_json.exists():
        raise RuntimeError(p.stdout[-2000:] + p.stderr[-2000:])
    ref = log.read_mcap(str(mcap))["/pbd/reference"]
    tt, sig, fm = ref["sim_time"], ref["sigma"], ref["f_measured"]
    gt = json.loads(plant_json.read_text())
    tr = {key: np.asarray(v) for key, v in gt["fixture_trace"].items()}
    # ground truth of the effective stiffness along y (eq. 25 in absolute coordinates): the
    # slope of the plate's contact force over the true p_a while pressed (spring, contact and
    # grasp compliance in series, as the paper's "effective" stiffness)
    pressed = tr["contact_force"] > 2.0
    pa_y = -0.5 * (tr["tcp_left"][:, 1] + tr["tcp_right"][:, 1])  # along the push
    loaded = pressed & (tr["contact_force"] > 0.3 * tr["contact_force"].max())
    slope = np.polyfit(pa_y[loaded], tr["contact_force"][loaded], 1)[0] if loaded.sum() > 3 else float("nan")
    force = np.linalg.norm(fm[:, 0:3], axis=1)
    contact = np.nonzero(force > 2.0)[0]
    if contact.size == 0:
        return {"k": k, "error": float("inf"), "settle_ms": float("inf"), "contact": False}
    c0 = contact[0]
    # while the push loads the contact (30-95 % of the peak force): the displacement changes
    # there, which is what a least-squares stiffness needs (a static press carries no
    # information about the slope, the release is no loading)
    peak = force.max()
    top = tt[c0 + int(np.argmax(force[c0:] >= 0.95 * peak))]
    t_tr, cf = tr["t"], tr["contact_force"]
    rows = np.nonzero((cf > 0.3 * peak) & (t_tr > tt[c0]) & (t_tr < top))[0]
    # the truth at each trace time: the slope of the plate's contact force over the true p_a
    # over the estimator's trailing window with its weights (window x decimation ticks,
    # alpha_s per estimator sample; eq. 25 with the exponentially weighted least squares),
    # from the true contact on. Along a press it is not constant: the other arm follows the
    # coupled impedance, and contact and grasp compliances are in series with the spring.
    sample_s = FIXTURE_ESTIMATOR["decimation"] * TICK_S
    window_s = FIXTURE_ESTIMATOR["window"] * sample_s
    touched = t_tr[np.argmax(cf > 0.0)]
    truth = np.full(len(rows), np.nan)
    for n, i in enumerate(rows):
        w = (t_tr > max(t_tr[i] - window_s, touched - 1e-9)) & (t_tr <= t_tr[i])
        if w.sum() >= 3:
            age = (t_tr[i] - t_tr[w]) / sample_s
            weight = FIXTURE_ESTIMATOR["alpha_s"] ** age
            truth[n] = np.polyfit(pa_y[w], cf[w], 1, w=np.sqrt(weight))[0]
    est = sig[np.clip(np.searchsorted(tt, t_tr[rows]), 0, len(tt) - 1), 1]
    rel = np.abs(est - truth) / np.abs(truth)
    err = float(np.nanmedian(rel))
    # settled: from the first loading time after which every estimate is within 10 %
    outside = np.nonzero(~(rel <= 0.10))[0]
    settle = (outside[-1] + 1) if outside.size else 0
    settle_ms = (t_tr[rows[settle]] - tt[c0]) * 1e3 if settle < rows.size else float("inf")
    return {"k": k, "sigma_a_y_median": float(np.median(est)), "local_truth_median": float(np.nanmedian(truth)),
            "local_truth_range": [float(np.nanmin(truth)), float(np.nanmax(truth))],
            "secant_truth": float(slope), "spring_only": 2.0 * k, "error": err,
            "error_vs_secant": float(abs(np.median(est) - slope) / slope),
            "settle_ms": settle_ms, "contact": True, "peak_force_n": float(force.max()),
            "plate_travel_mm": 1e3 * float(tr["displacement"].max())}


def overrun_attribution(mcap: pathlib.Path) -> dict:
    """Overruns of a paced session in the loop-statistics windows (``STATS_TICKS`` ticks) that
    overlap a re-encode (from a turn to its hand-over: the worker computes meanwhile), against
    the windows that do not."""
    m = log.read_mcap(str(mcap))
    ev, st = m["/pbd/events"], m["/pbd/loop_stats"]
    turns = ev["seq"][ev["kind"] == TEACH_TURN]
    handovers = ev["seq"][ev["kind"] == DMP_HANDOVER]
    end = st["seq"].astype(np.int64)
    start = end - STATS_TICKS
    busy = np.zeros(len(end), bool)
    for t0 in turns:
        after = handovers[handovers >= t0]
        t1 = after[0] if after.size else t0
        busy |= (start < t1) & (end >= t0)
    ov = st["overruns"]
    return {"overruns_in_reencode_windows": int(ov[busy].sum()), "reencode_windows": int(busy.sum()),
            "overruns_elsewhere": int(ov[~busy].sum()), "other_windows": int((~busy).sum()),
            "reencode_ms": [round(float(v), 3) for v in ev["value"][ev["kind"] == DMP_HANDOVER]]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=list(range(1, 11)))
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "pbd-ctrl"))
    ap.add_argument("--out", default=str(ROOT / "out" / "bench_refinement"))
    ap.add_argument("--prefix", default=f"pbd/bench-refine-{os.getpid()}")
    ap.add_argument("--fixture-only", action="store_true")
    ap.add_argument("--paced-runs", type=int, default=5, choices=range(1, 51), metavar="1..50",
                    help="paced teach sessions for the overrun count (default 5)")
    ap.add_argument("--catch-up-after-latch", action="store_true",
                    help="the refinement session with demo_teach.CATCH_UP_AFTER_LATCH (docs/teaching.md)")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)

    # a base skill file (format and settings) for the fixture's short skill
    base = out / "lfo_2026.json"
    learn.learn(learn.read_demo_dir(str(ROOT / "data" / "demos"))).save(str(base))
    fixture = [fixture_run(a, out, base, k) for k in (scene.FIXTURE_STIFFNESS_SOFT, scene.FIXTURE_STIFFNESS_STIFF)]
    for f in fixture:
        print(f"fixture {f['k']:.0f} N/m: " + json.dumps({k: (round(v, 4) if isinstance(v, float) else v)
                                                          for k, v in f.items()}))
    stiffness_error = max(f["error"] for f in fixture)
    settle_ms = max(f["settle_ms"] for f in fixture)
    # the same press at 2 kHz wall clock: overruns of the loop while teaching (the operator
    # pushes, the worker re-encodes at every turn), several sessions (each has only four turns)
    paced = [fixture_run(a, out, base, scene.FIXTURE_STIFFNESS_SOFT, paced_run=i) for i in range(a.paced_runs)]
    for i, r in enumerate(paced):
        print(f"paced teach session {i}: {json.dumps(r)}")
    total = {key: sum(r[key] for r in paced) for key in ("overruns_in_reencode_windows", "reencode_windows",
                                                          "overruns_elsewhere", "other_windows")}
    rate = {"reencode": total["overruns_in_reencode_windows"] / max(total["reencode_windows"], 1),
            "other": total["overruns_elsewhere"] / max(total["other_windows"], 1)}
    paced_ms = [x for r in paced for x in r["reencode_ms"]]
    print(f"paced teach sessions ({len(paced)}): overruns per 50 ms window {rate['reencode']:.2f} while re-encoding "
          f"({total['overruns_in_reencode_windows']} in {total['reencode_windows']}), {rate['other']:.2f} otherwise "
          f"({total['overruns_elsewhere']} in {total['other_windows']}); re-encode ms paced: median "
          f"{np.median(paced_ms) if paced_ms else float('nan'):.2f}, max {max(paced_ms, default=float('nan')):.2f}")

    results = []
    if not a.fixture_only:
        teach = load("demo_teach")
        for seed in a.seeds:
            d = out / f"seed_{seed}"
            d.mkdir(exist_ok=True)
            demos = learn.generate(seed, 5)
            lfo = d / "skill.json"
            learn.learn(demos.demos).save(str(lfo))
            try:
                r = teach.run_refinement(a.binary, lfo, d, f"{a.prefix}-{seed}", report=lambda _: None,
                                         refine_teach=teach.CATCH_UP_AFTER_LATCH if a.catch_up_after_latch else None)
                ie = r["insertion_errors"]
                # position errors [mm] at each insertion point: [LfO, refined]
                r["path_error_mm"] = {n: [round(ie["lfo"][n][0], 2), round(ie["refined"][n][0], 2)] for n in ie["refined"]}
                truth = json.loads((d / "truth_path.json").read_text())
                depth = scene.SceneParams().depth
                r["mouth_error"] = [[round(v, 2) for v in teach.mouth_error(f, truth, depth)]
                                    for f in (lfo, pathlib.Path(r["skill"]))]
                r = {k: v for k, v in r.items() if k not in ("insertion_errors", "figures")}
            except (RuntimeError, subprocess.TimeoutExpired) as e:  # a session that died: a failure
                r = {"success": False, "error": str(e)[-300:]}
            r["seed"] = seed
            results.append(r)
            print(f"seed {seed}: " + json.dumps(r))
    n = len(results)
    ok = sum(1 for r in results if r["success"])
    table = [r for r in results if "path_error_mm" in r]
    if table:
        print("path error at the insertion points, LfO -> refined [mm] (docs/teaching.md):")
        for r in table:
            pe = r["path_error_mm"]
            sp = r.get("speed_pass")
            sweep = f"  speed pass to {sp['progress']:.2f} of {sp['insertion_end']:.2f}" if sp else ""
            me = r["mouth_error"]
            print(f"  seed {r['seed']:>4}: relative {pe['relative'][0]:5.2f} -> {pe['relative'][1]:5.2f}  absolute "
                  f"{pe['absolute'][0]:5.2f} -> {pe['absolute'][1]:5.2f}  A's mouth {me[0][0]:5.2f} -> "
                  f"{me[1][0]:5.2f} mm {me[0][1]:4.1f} -> {me[1][1]:4.1f} deg  "
                  f"{'assembles' if r['success'] else 'fails'}{sweep}")
        swept = [r for r in table if r.get("speed_pass")]
        if swept:  # the sweep that teaches nu(x) (docs/teaching.md): how many went through
            print(f"  speed pass through the absolute insertion: {sum(r['speed_pass']['reached'] for r in swept)}"
                  f"/{len(swept)}")
        for name in ("relative", "absolute"):
            print(f"  mean {name}: {np.mean([r['path_error_mm'][name][0] for r in table]):.2f} -> "
                  f"{np.mean([r['path_error_mm'][name][1] for r in table]):.2f}")
        print(f"  mean at A's mouth: {np.mean([r['mouth_error'][0][0] for r in table]):.2f} -> "
              f"{np.mean([r['mouth_error'][1][0] for r in table]):.2f} mm")
    def mx(key):
        vals = [r[key] for r in results if r.get(key) is not None]
        return max(vals) if vals else float("nan")
    errs = [r["insertion_path_error_mm"] for r in results if r["success"]]
    reencode = [x for r in results for x in r.get("reencode_ms", [])]
    print(f"passes_to_success={mx('passes'):.0f} cycles={mx('cycles'):.0f} teach_time_s={mx('teach_time_s'):.1f} "
          f"success_after_refinement={ok}/{n} "
          f"insertion_path_error_mm={np.mean(errs) if errs else float('nan'):.2f} "
          f"reencode_ms_p99={np.percentile(reencode, 99) if reencode else float('nan'):.2f} "
          f"teach_overruns={int(np.median([r['overruns'] for r in paced]))} stiffness_error={stiffness_error:.3f} "
          f"stiffness_settle_ms={settle_ms:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
