"""`make demo` final step: the refined skill played autonomously on randomised scenes.

Takes the skill learned from observation (``out/skill.json``) and its refinement by the
simulated teacher (``out/refined_skill.json``, ``examples/demo_teach.py``), and plays them in
``pbd-ctrl`` mode ``play`` (move to the initial configuration, then the skill at its learned
speed with the stiffness adapted by eq. 33-34 and the W_a schedule) on a few randomised scenes
(grasp offsets, pedestal position, friction, clearance; the controller is not told), scored by
the plant's ground truth (``pbd_sim.trials``). Prints the outcome table, writes
``out/play_trials.{csv,json,png}`` and, from the log of the first refined trial, a figure like
the paper's Fig. 7 and 8 (``out/fig8_play.png``: stiffness K(x) and W_a along the run, the
relative force, the joint velocities of both arms), and films the first scene once more
(``out/final_assembly.mp4``, rendered offscreen by the plant). Exits 0 when the trials ran.
"""

from __future__ import annotations

import argparse
import glob
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "sim"))

from pbd_sim import trials  # noqa: E402


def fig8(mcap: pathlib.Path, out: pathlib.Path) -> pathlib.Path:
    """K(x), W_a, the relative force and the joint velocities of one play run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pbd import log

    m = log.read_mcap(str(mcap))
    r, s = m["/pbd/reference"], m["/pbd/state"]
    playing = r["phase"] < 1.0
    t = r["sim_time"]
    fig, ax = plt.subplots(4, 1, sharex=True, figsize=(8, 9), constrained_layout=True)
    for k, name in enumerate("xyz"):
        ax[0].plot(t[playing], r["stiffness"][playing, 6 + k], lw=1.0, label=f"K_r,{name}")
        ax[0].plot(t[playing], r["stiffness"][playing, k], lw=0.8, ls="--", label=f"K_a,{name}")
    ax[0].set(ylabel="N/m", title="stiffness adapted along the phase (eq. 33-34)")
    ax[0].legend(ncol=3, fontsize=7)
    ax[1].plot(t[playing], r["w_a"][playing, 0], lw=1.2, label="W_a")
    ax[1].plot(t[playing], r["nu"][playing], lw=1.0, label="nu")
    ax[1].set(ylabel="-", title="absolute-task weight and speed scale")
    ax[1].legend()
    for k, name in enumerate("xyz"):
        ax[2].plot(t[playing], r["f_measured"][playing, 6 + k], lw=0.8, label=f"F_r,{name}")
    ax[2].set(ylabel="N", title="measured relative force (Fig. 7)")
    ax[2].legend(ncol=3, fontsize=7)
    ts, qd = s["sim_time"], s["qdot"]
    on = (ts >= t[playing][0]) if playing.any() else np.ones_like(ts, bool)
    for j in range(1, 8):
        ax[3].plot(ts[on], qd[on, j], lw=0.7, color="tab:blue", alpha=0.6)
        ax[3].plot(ts[on], qd[on, 7 + j], lw=0.7, color="tab:red", alpha=0.6)
    ax[3].set(xlabel="time [s]", ylabel="rad/s", title="joint velocities, left (blue) and right (red) arm (Fig. 8)")
    path = out / "fig8_play.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "pbd-ctrl"))
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--seeds", default="1,2,3", help="scene seeds (comma separated)")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out)
    skills = {"lfo": str(out / "skill.json"), "refined": str(out / "refined_skill.json")}
    seeds = [int(s) for s in a.seeds.split(",") if s]
    work = out / "play_trials"
    for old in glob.glob(str(work / "*")):
        pathlib.Path(old).unlink()
    job_list = [trials.Job("adaptive", s) for s in seeds] + [trials.Job("lfo", seeds[0])]
    results = trials.run_trials(a.binary, skills, job_list, workers=2, work=work, log=True)
    for r in results:
        scene = r.scene or {}
        print(f"play: {r.variant:<9} seed {r.seed}: {'ASSEMBLED' if r.success else 'failed'} (relative depth "
              f"{r.depth_ratio:.2f}, misalignment {r.misalignment_deg:.1f} deg, latched {r.latched}, seated {r.seated}, "
              f"limits ok {r.limits_ok}); peak force relative {r.peak_force_relative:.1f} N, absolute "
              f"{r.peak_force_absolute:.1f} N; execution {r.execution_s or float('nan'):.2f} s; clearance "
              f"{scene.get('clearance', float('nan')) * 1e3:.2f} mm{'; fault ' + r.fault if r.fault else ''}")
    print(trials.table(trials.summarise(results)))
    files = trials.write_results(results, out, "play_trials") + [trials.plot_results(results, out, "play_trials")]
    logs = sorted(work.glob(f"adaptive-{seeds[0]}-*.mcap"))
    if logs:
        files.append(fig8(logs[0], out))
    # the first scene once more, filmed (offscreen; EGL without a display)
    mp4 = out / "final_assembly.mp4"
    filmed = trials.run_trial(a.binary, skills["refined"], seeds[0], "adaptive", trials.VARIANTS["adaptive"].play,
                              work, record=mp4)
    if mp4.exists():
        files.append(mp4)
    print(f"play: filmed seed {seeds[0]} again: {'ASSEMBLED' if filmed.success else 'failed'}"
          f"{'; fault ' + filmed.fault if filmed.fault else ''}")
    print("play: " + ", ".join(str(f) for f in files))
    return 0 if all(r.fault is None or "exit" not in r.fault for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
