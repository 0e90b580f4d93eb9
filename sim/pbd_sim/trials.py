"""Scored, randomised trials of a skill played autonomously (``pbd-ctrl`` mode ``play``).

One trial is one ``pbd-ctrl run`` with its own plant process under its own iceoryx2 prefix:
the plant draws a randomised scene from the trial's seed (:mod:`pbd_sim.randomise`; the
controller is not told), the controller moves the robot to the skill's initial configuration
and plays the skill, and the plant ends the run a second after the release. Each trial is
scored by the plant's ground truth (success: relative depth >= 90 % with <= 2 deg
misalignment, the joined tube seated within 3 mm, no joint position, velocity or torque limit exceeded) with the
peak contact forces of both insertions, the execution time (skill start to release, without
the move to the initial configuration) and the faults. A trial whose processes die or time
out is scored as a fault and the run goes on.

:func:`run_trials` runs trials in parallel on this machine (a thread per running trial, each
waiting on its two processes); :func:`run_trials_ray` runs each trial as a Ray task on a
cluster (or a local Ray). :data:`VARIANTS` are the baselines of the benchmark.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import subprocess
import sys
import time
import uuid
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Callable, Iterable, Sequence

#: the cap on a trial's simulated time [s] (move + skill at nu_min would take longer: a skill
#: that stalls is a failed trial, not a hung benchmark)
MAX_SIM_S = 60.0
#: wall-clock limit of one trial [s]
TRIAL_TIMEOUT_S = 300.0
#: the repository (``pbd-ctrl``'s default plant command and paths are relative to it)
REPO = pathlib.Path(__file__).resolve().parents[2]


@dataclasses.dataclass(frozen=True)
class Variant:
    """A way to play: which skill (``"lfo"`` or ``"refined"``) and the ``[play]`` settings."""

    name: str
    skill: str
    play: dict
    description: str


#: the benchmark's variants: (a) the skill learned from observation only, (b) the refined
#: skill at fixed stiffness ``K = kappa`` with ``W_a = I``, (c) the refined skill with
#: stiffness adaptation (eq. 33-34) and the ``W_a`` schedule, (d) (c) at the demonstration's
#: speed instead of the learned ``nu(x)``
VARIANTS = {
    "lfo": Variant("lfo", "lfo", {}, "learning from observation only"),
    "fixed": Variant("fixed", "refined", {"adapt_stiffness": False, "w_a_schedule": False, "contact_s": 0.0},
                     "refined, K = kappa, W_a = I, no slow-down at contacts"),
    "adaptive": Variant("adaptive", "refined", {}, "refined, adapted K, W_a schedule, slowed at contacts"),
    "nominal_speed": Variant("nominal_speed", "refined", {"learned_speed": False},
                             "refined and adapted, at the demonstration's speed (slowed at contacts)"),
}

#: ``[gains]`` and ``[payload]`` of every trial: the controller's default gains and the tubes'
#: masses (what the grippers hold; the controller compensates them)
TRIAL_GAINS: dict = {}
TRIAL_PAYLOAD = {"left_mass": 0.15, "right_mass": 0.12}


@dataclasses.dataclass
class TrialResult:
    """One trial's outcome (ground truth from the plant; times from the controller)."""

    variant: str
    seed: int
    success: bool
    relative_success: bool
    seated: bool
    limits_ok: bool
    latched: bool
    depth_ratio: float
    misalignment_deg: float
    seat_height_error_mm: float
    #: peak contact force A-B until the latch snapped, and with the snap [N]
    peak_force_relative: float
    peak_force_relative_with_latch: float
    #: peak contact force joined tube - pedestal until the hands let go, and with the settling
    #: after the release [N]
    peak_force_absolute: float
    peak_force_absolute_with_release: float
    #: largest joint speed over its limit (plant ground truth; > 1: a velocity limit exceeded)
    max_velocity_ratio: float
    execution_s: float | None
    move_s: float | None
    faults: int
    fault: str | None
    wall_s: float
    scene: dict | None

    def row(self) -> dict:
        return dataclasses.asdict(self)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(float(v)) if isinstance(v, float) else str(v)


def scenario(skill: pathlib.Path, play: dict, prefix: str, plant_json: pathlib.Path, seed: int,
             ranges: pathlib.Path | None = None, log: pathlib.Path | None = None,
             release_settle_s: float = 1.0, record: pathlib.Path | None = None) -> str:
    """The ``pbd-ctrl`` scenario (TOML) of one trial (``record``: an MP4 of it, rendered by
    the plant)."""
    args = ["--json", str(plant_json), "--randomise", str(seed), "--stop-after-release", str(release_settle_s)]
    if ranges is not None:
        args += ["--randomise-ranges", str(ranges)]
    lines = ['mode = "play"', "[plant]", f"duration = {MAX_SIM_S}", f"args = {_toml_value(args)}",
             f"record = {json.dumps(str(record) if record else '')}",
             f"prefix = {json.dumps(prefix)}", "[log]", f"path = {json.dumps(str(log) if log else '')}",
             # a recorded trial's plant renders a frame in tens of milliseconds (more under load):
             # a longer silence before the watchdog acts (2 s instead of 100 ms)
             *(["[watchdog]", "timeout_ticks = 4000"] if record else []),
             "[gains]", *(f"{k} = {_toml_value(v)}" for k, v in TRIAL_GAINS.items()),
             "[payload]", *(f"{k} = {_toml_value(v)}" for k, v in TRIAL_PAYLOAD.items()),
             "[play]", f"skill = {json.dumps(str(skill))}", *(f"{k} = {_toml_value(v)}" for k, v in play.items())]
    return "\n".join(lines) + "\n"


def _fault(variant: str, seed: int, why: str, wall: float) -> TrialResult:
    nan = float("nan")
    return TrialResult(variant, seed, False, False, False, False, False, nan, nan, nan, nan, nan, nan, nan, nan,
                       None, None, 0, why, wall, None)


def run_trial(binary: str, skill: str | pathlib.Path, seed: int, variant: str = "adaptive", play: dict | None = None,
              work: str | pathlib.Path | None = None, ranges: str | pathlib.Path | None = None,
              log: bool = False, cwd: str | pathlib.Path | None = None,
              record: str | pathlib.Path | None = None) -> TrialResult:
    """Plays `skill` on the scene of `seed` (``play``: ``[play]`` settings) and scores it.
    `work`: the folder for the trial's files (a temporary one by default); `log`: also write
    the MCAP log there; `record`: an MP4 of the trial; `cwd`: where ``pbd-ctrl`` runs (default: the repository, whose
    ``.venv`` its default plant command uses). Never raises for what happens in the trial
    (faults are results)."""
    work = pathlib.Path(work) if work else pathlib.Path(os.environ.get("TMPDIR", "/tmp")) / "pbd-trials"
    tag = f"{variant}-{seed}-{uuid.uuid4().hex[:6]}"
    work.mkdir(parents=True, exist_ok=True)
    plant_json = work / f"{tag}_plant.json"
    cfg = work / f"{tag}.toml"
    cfg.write_text(scenario(pathlib.Path(skill).resolve(), play or {}, f"pbd-trial/{os.getpid()}-{tag}", plant_json,
                            seed, pathlib.Path(ranges).resolve() if ranges else None,
                            work / f"{tag}.mcap" if log else None,
                            record=pathlib.Path(record).resolve() if record else None))
    t0 = time.monotonic()
    try:
        run = subprocess.run([binary, "run", "--config", str(cfg)], capture_output=True, text=True,
                             timeout=TRIAL_TIMEOUT_S, cwd=cwd or REPO)
    except (subprocess.TimeoutExpired, OSError) as e:
        return _fault(variant, seed, f"{type(e).__name__}: {e}", time.monotonic() - t0)
    wall = time.monotonic() - t0
    summary = next((json.loads(x)["pbd_ctrl"] for x in run.stdout.splitlines() if x.startswith('{"pbd_ctrl"')), None)
    try:
        gt = json.loads(plant_json.read_text())
    except (OSError, ValueError):
        gt = None
    if summary is None or gt is None:
        tail = (run.stderr or run.stdout).strip().splitlines()[-3:]
        return _fault(variant, seed, f"exit {run.returncode}: {' | '.join(tail)}", wall)
    play_status = summary.get("play") or {}
    ins, seat, lim = gt["insertion"], gt["seat"], gt["limits"]
    limits_ok = all(lim[k] == 0 for k in ("joint_violations", "velocity_violations", "torque_violations"))
    fault = gt["error"] or (None if summary["faults"] == 0 else f"{summary['faults']} watchdog faults")
    success = bool(ins["success"] and seat["success"] and limits_ok and fault is None)
    return TrialResult(
        variant=variant, seed=seed, success=success, relative_success=bool(ins["success"]),
        seated=bool(seat["success"]), limits_ok=limits_ok, latched=bool(gt["latched"]),
        depth_ratio=ins["depth_ratio"], misalignment_deg=ins["misalignment_deg"],
        seat_height_error_mm=seat["height_error"] * 1e3,
        peak_force_relative=gt["peak_force"]["relative_insertion"],
        peak_force_relative_with_latch=gt["peak_force"]["relative_with_latch"],
        peak_force_absolute=gt["peak_force"]["absolute_insertion"],
        peak_force_absolute_with_release=gt["peak_force"]["absolute_with_release"],
        max_velocity_ratio=lim["max_velocity_ratio"],
        execution_s=play_status.get("execution_s"), move_s=play_status.get("move_s"),
        faults=summary["faults"], fault=fault, wall_s=wall, scene=gt.get("scene"))


def progress_bar(done: int, total: int, width: int = 30, out=sys.stderr) -> None:
    """A one-line progress bar on `out` (a terminal)."""
    n = int(width * done / max(total, 1))
    out.write(f"\r[{'#' * n}{'.' * (width - n)}] {done}/{total}")
    if done == total:
        out.write("\n")
    out.flush()


@dataclasses.dataclass(frozen=True)
class Job:
    variant: str
    seed: int


def jobs(variants: Iterable[str], seeds: Iterable[int]) -> list[Job]:
    return [Job(v, s) for v in variants for s in seeds]


def run_trials(binary: str, skills: dict[str, str], job_list: Sequence[Job], workers: int = 2,
               work: str | pathlib.Path | None = None, ranges=None, log: bool = False,
               on_done: Callable[[int, int], None] | None = progress_bar) -> list[TrialResult]:
    """Runs the trials on this machine, `workers` at a time (each trial is a controller and a
    plant process; their threads here only wait). `skills` maps ``"lfo"``/``"refined"`` to
    skill files. Results in the order of `job_list`."""
    if not 1 <= workers <= 64:
        raise ValueError(f"workers must be in 1..64, got {workers}")
    results: list[TrialResult | None] = [None] * len(job_list)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(run_trial, binary, skills[VARIANTS[j.variant].skill], j.seed, j.variant,
                               VARIANTS[j.variant].play, work, ranges, log): i for i, j in enumerate(job_list)}
        done = 0
        for f in as_completed(futures):
            results[futures[f]] = f.result()
            done += 1
            if on_done:
                on_done(done, len(job_list))
    return [r for r in results if r is not None]


def run_trials_ray(binary: str, skills: dict[str, str], job_list: Sequence[Job], address: str | None = None,
                   ranges=None, on_done: Callable[[int, int], None] | None = progress_bar) -> list[TrialResult]:
    """Runs each trial as a Ray task (controller and plant on one node; one CPU each trial).
    `address`: a cluster (``ray://...`` or ``host:port``); ``None`` starts a local Ray. The
    binary and the skill files must exist at the same paths on every node (a shared file
    system or the same checkout)."""
    import ray  # optional: requirements-bench.txt

    # the workers import this module: its folder on their path (same checkout on every node)
    sim = str(pathlib.Path(__file__).resolve().parents[1])
    path = os.pathsep.join(p for p in (sim, os.environ.get("PYTHONPATH", "")) if p)
    ray.init(address=address, ignore_reinit_error=True, include_dashboard=False, log_to_driver=False,
             runtime_env={"env_vars": {"PYTHONPATH": path}})
    task = ray.remote(num_cpus=1)(run_trial)
    refs = [task.remote(binary, skills[VARIANTS[j.variant].skill], j.seed, j.variant, VARIANTS[j.variant].play,
                        None, ranges) for j in job_list]
    pending = list(refs)
    while pending:
        _, pending = ray.wait(pending, num_returns=1)
        if on_done:
            on_done(len(refs) - len(pending), len(refs))
    return ray.get(refs)


def _median(xs: list[float]) -> float:
    xs = sorted(x for x in xs if x is not None and x == x)
    if not xs:
        return float("nan")
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def summarise(results: Sequence[TrialResult]) -> dict[str, dict]:
    """Per variant: trials, success rate, relative-insertion success, faults, median peak
    forces and execution time."""
    out: dict[str, dict] = {}
    for v in dict.fromkeys(r.variant for r in results):
        rs = [r for r in results if r.variant == v]
        ok = [r for r in rs if r.fault is None]
        out[v] = {
            "trials": len(rs),
            "success_rate": sum(r.success for r in rs) / len(rs),
            "relative_success_rate": sum(r.relative_success for r in rs) / len(rs),
            "faults": sum(r.fault is not None for r in rs),
            "peak_force_relative_median": _median([r.peak_force_relative for r in ok]),
            "peak_force_absolute_median": _median([r.peak_force_absolute for r in ok]),
            "execution_s_median": _median([r.execution_s for r in ok]),
            "max_velocity_ratio_max": max((r.max_velocity_ratio for r in ok), default=float("nan")),
        }
    return out


def table(summary: dict[str, dict]) -> str:
    """The per-variant summary as a text table."""
    head = (f"{'variant':<14} {'trials':>6} {'success':>8} {'rel. ins.':>9} {'faults':>6} {'F_rel N':>8} "
            f"{'F_abs N':>8} {'exec s':>7} {'qd/max':>7}")
    rows = [head, "-" * len(head)]
    for v, s in summary.items():
        rows.append(f"{v:<14} {s['trials']:>6} {s['success_rate']:>8.2f} {s['relative_success_rate']:>9.2f} "
                    f"{s['faults']:>6} {s['peak_force_relative_median']:>8.1f} {s['peak_force_absolute_median']:>8.1f} "
                    f"{s['execution_s_median']:>7.2f} {s['max_velocity_ratio_max']:>7.2f}")
    return "\n".join(rows)


def write_results(results: Sequence[TrialResult], out: pathlib.Path, stem: str = "trials") -> list[pathlib.Path]:
    """Writes the trials as CSV and JSON (``<stem>.csv``, ``<stem>.json``) under `out`."""
    import csv

    out.mkdir(parents=True, exist_ok=True)
    rows = [r.row() for r in results]
    js = out / f"{stem}.json"
    js.write_text(json.dumps({"trials": rows, "summary": summarise(results)}, indent=1))
    cs = out / f"{stem}.csv"
    with cs.open("w", newline="") as f:
        keys = [k for k in rows[0] if k != "scene"] if rows else []
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    return [cs, js]


def plot_results(results: Sequence[TrialResult], out: pathlib.Path, stem: str = "trials") -> pathlib.Path:
    """Success rate, peak relative-insertion force and execution time per variant (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = summarise(results)
    names = list(s)
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    ax[0].bar(names, [s[n]["success_rate"] for n in names], color="tab:green")
    ax[0].set(ylim=(0, 1.05), ylabel="success rate", title="assembly success (ground truth)")
    forces = [[r.peak_force_relative for r in results if r.variant == n and r.fault is None] for n in names]
    ax[1].boxplot([f if f else [0.0] for f in forces], tick_labels=names)
    ax[1].set(ylabel="N", title="peak contact force, relative insertion")
    times = [[r.execution_s for r in results if r.variant == n and r.execution_s is not None] for n in names]
    ax[2].boxplot([t if t else [0.0] for t in times], tick_labels=names)
    ax[2].set(ylabel="s", title="execution time (start to release)")
    for a in ax:
        a.tick_params(axis="x", rotation=20)
    fig.tight_layout()
    path = out / f"{stem}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
