"""Randomised bi-manual assembly trials: the embedded skill learned from observation and its
refinement by the simulated teacher, played autonomously (``pbd-ctrl`` mode ``play``) on
randomised scenes (``docs/randomisation.md``: grasp offsets and tilts, pedestal position,
friction, a 0.8-1.2 mm clearance), scored by the plant's ground truth (``pbd_sim.trials``).

Variants, each on the same seeds: ``lfo`` (a: learning from observation only), ``fixed`` (b:
refined, K = kappa, W_a = I), ``adaptive`` (c: refined, K = max(kappa - Sigma(x), floor) by eq.
33-34 and the W_a schedule), ``nominal_speed`` (d: (c) at the demonstration's speed).

    python bench/assembly_trials.py [--trials 100] [--first-seed 0] [--variants lfo,fixed,...]
        [--workers 2] [--ray [ADDRESS]] [--ranges ranges.json] [--skill-dir out/trials]
        [--play '{"force_gain": [0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0]}']

``--play`` adds ``[play]`` settings (JSON) on top of every variant's own, to try a setting on
the same seeds.

Writes ``out/assembly_trials.{csv,json,png}`` and ends with one line
``success_rate=<c> lfo_success_rate=<a> fixed_success_rate=<b> nominal_speed_success_rate=<d>
peak_force_ratio=<median peak relative-insertion force of c / of b> time_ratio=<median
execution time of c (skill start to release) / mean demonstration duration>
trials_per_min=<>``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "sim"))
sys.path.insert(0, str(ROOT / "examples"))

from pbd_sim import trials  # noqa: E402


def skills(binary: str, folder: pathlib.Path, catch_up_after_latch: bool = False) -> dict[str, str]:
    """The LfO skill of the embedded demonstrations and its refinement (made once, reused;
    ``catch_up_after_latch``: the refinement session with ``demo_teach.CATCH_UP_AFTER_LATCH``)."""
    folder.mkdir(parents=True, exist_ok=True)
    lfo, refined = folder / "skill.json", folder / "refined_skill.json"
    if not lfo.exists():
        subprocess.run([str(ROOT / "target/release/pbd-learn"), "demo", "--demos", str(ROOT / "data/demos"),
                        "-o", str(lfo)], check=True, capture_output=True)
    if not refined.exists():
        import demo_teach

        demo_teach.run_refinement(binary, lfo, folder, f"pbd/bench-trials-{id(folder)}", report=lambda *_: None,
                                  refine_teach=demo_teach.CATCH_UP_AFTER_LATCH if catch_up_after_latch else None)
    return {"lfo": str(lfo), "refined": str(refined)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=100, help="trials per variant (1..10000)")
    ap.add_argument("--first-seed", type=int, default=0, help="seeds first-seed .. first-seed + trials - 1")
    ap.add_argument("--variants", default=",".join(trials.VARIANTS), help=f"any of {', '.join(trials.VARIANTS)}")
    ap.add_argument("--workers", type=int, default=2, help="trials at once on this machine (1..64)")
    ap.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                    help="run each trial as a Ray task (no ADDRESS: a local Ray)")
    ap.add_argument("--ranges", help="randomisation ranges JSON (pbd_sim.randomise.Ranges keys)")
    ap.add_argument("--binary", default=str(ROOT / "target/release/pbd-ctrl"))
    ap.add_argument("--skill-dir", default=str(ROOT / "out/trials"), help="where the two skills are made/kept")
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--play", type=json.loads, default={},
                    help="[play] settings as JSON, added to every variant's (e.g. '{\"floor\": 200}')")
    ap.add_argument("--catch-up-after-latch", action="store_true",
                    help="refine with demo_teach.CATCH_UP_AFTER_LATCH (docs/teaching.md; a fresh --skill-dir)")
    a = ap.parse_args(argv)
    if not isinstance(a.play, dict):
        ap.error("--play must be a JSON object")
    variants = [v for v in a.variants.split(",") if v]
    unknown = [v for v in variants if v not in trials.VARIANTS]
    if unknown or not variants:
        ap.error(f"unknown variants {unknown}; known: {', '.join(trials.VARIANTS)}")
    if not 1 <= a.trials <= 10000 or a.first_seed < 0:
        ap.error("--trials must be in 1..10000 and --first-seed >= 0")
    for v in variants:
        trials.VARIANTS[v] = dataclasses.replace(trials.VARIANTS[v], play={**trials.VARIANTS[v].play, **a.play})
    sk = skills(a.binary, pathlib.Path(a.skill_dir), a.catch_up_after_latch)
    seeds = range(a.first_seed, a.first_seed + a.trials)
    job_list = trials.jobs(variants, seeds)
    t0 = time.monotonic()
    if a.ray:
        results = trials.run_trials_ray(a.binary, sk, job_list, None if a.ray == "local" else a.ray, a.ranges)
    else:
        results = trials.run_trials(a.binary, sk, job_list, workers=a.workers, ranges=a.ranges)
    per_min = len(results) / (time.monotonic() - t0) * 60.0
    summary = trials.summarise(results)
    out = pathlib.Path(a.out)
    files = trials.write_results(results, out, "assembly_trials") + [trials.plot_results(results, out, "assembly_trials")]
    print(trials.table(summary))
    print("files: " + ", ".join(str(f) for f in files))
    demos = json.loads(pathlib.Path(sk["refined"]).read_text())["provenance"]["demos"]
    demo_s = sum(d["duration_s"] for d in demos) / len(demos)

    def rate(v):
        return f"{summary[v]['success_rate']:.2f}" if v in summary else "nan"

    def ratio(num, den):
        return num / den if den and den == den and num == num else float("nan")

    force = ratio(summary.get("adaptive", {}).get("peak_force_relative_median", float("nan")),
                  summary.get("fixed", {}).get("peak_force_relative_median", float("nan")))
    time_ratio = ratio(summary.get("adaptive", {}).get("execution_s_median", float("nan")), demo_s)
    print(f"success_rate={rate('adaptive')} lfo_success_rate={rate('lfo')} fixed_success_rate={rate('fixed')} "
          f"nominal_speed_success_rate={rate('nominal_speed')} peak_force_ratio={force:.2f} "
          f"time_ratio={time_ratio:.2f} trials_per_min={per_min:.1f}"
          f"{' (ray)' if a.ray else f' ({a.workers} workers)'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
