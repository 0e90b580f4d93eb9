"""The trial runner's mechanics with a few short trials (``pbd_sim.trials``; the scored
benchmark is ``bench/assembly_trials.py``): a trial is a real ``pbd-ctrl`` play run against
the randomised plant, scored by ground truth; trials run in parallel without crosstalk; the
learned speed shortens the execution; a trial whose processes fail is a fault, not a crash."""

import json
import os
import subprocess

import pytest

from pbd_sim import trials

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def lfo_skill(tmp_path_factory, pbd_ctrl) -> str:
    """The skill learned from the embedded demonstrations (no refinement)."""
    path = tmp_path_factory.mktemp("trials") / "skill.json"
    learn = os.path.join(os.path.dirname(pbd_ctrl), "pbd-learn")
    if not os.path.exists(learn):
        subprocess.run(["cargo", "build", "--release", "-p", "pbd-learn"], cwd=REPO, check=True)
    subprocess.run([learn, "demo", "--demos", os.path.join(REPO, "data", "demos"), "-o", str(path)],
                   check=True, capture_output=True)
    return str(path)


def test_scenario_is_a_play_run_with_a_randomised_plant(tmp_path):
    text = trials.scenario(tmp_path / "s.json", {"adapt_stiffness": False, "nu_scale": 1.5}, "pbd/x",
                           tmp_path / "p.json", 7)
    assert 'mode = "play"' in text
    assert '"--randomise", "7"' in text and '"--stop-after-release", "1.0"' in text
    assert "adapt_stiffness = false" in text and "nu_scale = 1.5" in text
    assert "left_mass = 0.15" in text


def test_parallel_trials_are_scored_and_the_learned_speed_shortens_them(lfo_skill, pbd_ctrl, tmp_path):
    # a "refined" skill: the LfO skill with a constant learned speed nu(x) = 2
    sk = json.loads(open(lfo_skill).read())
    alpha = sk["dmp"]["settings"]["alpha_x"]
    import numpy as np
    from pbd import dmp

    nu = dmp.PhaseSignal.constant(np.array([2.0]), n_basis=10, alpha_x=alpha)
    sk["refinement"]["nu"] = json.loads(nu.to_json())
    fast = tmp_path / "fast.json"
    fast.write_text(json.dumps(sk))
    skills = {"lfo": lfo_skill, "refined": str(fast)}
    job_list = [trials.Job("lfo", 3), trials.Job("lfo", 4), trials.Job("adaptive", 3)]
    done = []
    results = trials.run_trials(pbd_ctrl, skills, job_list, workers=2, work=tmp_path,
                                on_done=lambda d, n: done.append((d, n)))
    assert done[-1] == (3, 3)
    a3, a4, fast3 = results
    for r in results:
        assert r.fault is None, r.fault
        assert r.execution_s is not None and r.move_s is not None
        # success is the conjunction of the ground-truth criteria
        assert r.success == (r.relative_success and r.seated and r.limits_ok)
        assert r.max_velocity_ratio <= 1.0 or not r.limits_ok
    # each trial ran its own scene (the controller is not told)
    assert a3.scene["seed"] == 3 and a4.scene["seed"] == 4 and a3.scene != a4.scene
    assert a3.scene == fast3.scene
    # the phase runs open loop (it waits only for a hand that lags its reference by more than
    # [play] wait_lag_m[0], 5 cm; these do not): at nu = 1 the release comes at its nominal
    # time (a little later: the joint velocity limits slow one stretch of the posture path, the
    # same on every scene); at nu = 2 in not much more than half of it (the limits slow the
    # fast parts more)
    release_t = next(g["t"] for g in sk["gripper"] if g["action"] == "open")
    assert release_t <= a3.execution_s <= 1.1 * release_t
    assert a4.execution_s == pytest.approx(a3.execution_s, abs=1e-6)
    assert release_t / 2 < fast3.execution_s < 0.75 * a3.execution_s
    s = trials.summarise(results)
    assert s["lfo"]["trials"] == 2
    files = trials.write_results(results, tmp_path / "out")
    assert all(f.exists() for f in files)
    assert "lfo" in trials.table(s)


def test_a_trial_whose_processes_fail_is_a_fault(lfo_skill, pbd_ctrl, tmp_path):
    r = trials.run_trial(str(tmp_path / "no-such-binary"), lfo_skill, 1, work=tmp_path)
    assert r.fault is not None and not r.success
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    r = trials.run_trial(pbd_ctrl, bad, 1, work=tmp_path)
    assert r.fault is not None and "exit" in r.fault and not r.success
    with pytest.raises(ValueError):
        trials.run_trials(pbd_ctrl, {"lfo": lfo_skill}, [], workers=0)
