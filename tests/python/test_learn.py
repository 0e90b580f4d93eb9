"""pbd.learn from Python: demo files, the pipeline step by step, scoring against ground truth."""

import json
import os
import pathlib
import sys

import numpy as np
import pytest

from pbd import dmp, learn

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "sim"))


@pytest.fixture(scope="module")
def demo_set():
    return learn.generate(seed=11, n_demos=5)


@pytest.fixture(scope="module")
def learned(demo_set):
    return learn.learn(demo_set.demos)


def test_demo_arrays_and_text_round_trip(demo_set, tmp_path):
    d = demo_set.demos[0]
    assert d.angles.shape == (len(d), 8) and d.times.shape == (len(d),)
    assert np.all(np.diff(d.times) > 0)
    path = tmp_path / "a.demo"
    d.save(str(path))
    back = learn.read_demo(str(path))
    np.testing.assert_allclose(back.angles, d.angles, atol=1e-6)
    assert back.upper_arm == pytest.approx(d.upper_arm)
    w = back.wrist_poses()
    assert w["p1"].shape == (len(d), 3) and w["q2"].shape == (len(d), 4)
    np.testing.assert_allclose(np.linalg.norm(w["q1"], axis=1), 1.0, atol=1e-9)


def test_bad_files_raise_value_error_with_position():
    head = "# pbd-demo 1\n# upper_arm: 0.3 0.3\n# forearm: 0.35 0.35\n"
    with pytest.raises(ValueError, match=r":5:7: .*finite"):
        learn.parse_demo(head + "0.0 0 0 0 1 0 0 0 1\n0.1 0 nan 0 1 0 0 0 1\n", "f.demo")
    with pytest.raises(ValueError, match="backwards"):
        learn.parse_demo(head + "0.2 0 0 0 1 0 0 0 1\n0.1 0 0 0 1 0 0 0 1\n")
    with pytest.raises(ValueError, match="at least 2"):
        learn.parse_demo(head + "0.2 0 0 0 1 0 0 0 1\n")
    with pytest.raises(ValueError, match="format version 9"):
        learn.parse_demo(head.replace("pbd-demo 1", "pbd-demo 9"))
    with pytest.raises(ValueError, match="at least 2 are needed"):
        learn.learn(learn.generate(seed=1, n_demos=1).demos)


def test_embedded_demo_set_loads():
    demos = learn.read_demo_dir(str(ROOT / "data" / "demos"))
    assert len(demos) == 5
    truth = json.loads((ROOT / "data" / "demos" / "truth.json").read_text())
    assert truth["format"] == "pbd-demo-truth" and len(truth["demos"]) == 5


def test_observe_demo_gives_absolute_and_relative_coordinates(demo_set):
    o = learn.observe_demo(demo_set.demos[0])
    n = len(o["times"])
    assert o["p_a"].shape == (n, 3) and o["q_r"].shape == (n, 4)
    np.testing.assert_allclose(o["p_a"], 0.5 * (o["p1"] + o["p2"]), atol=1e-12)  # eq. 1
    np.testing.assert_allclose(np.diff(o["times"])[:-1], 1.0 / 30.0, atol=1e-9)  # resampled


def test_pipeline_steps_and_scores(demo_set, learned):
    aligned = learned.aligned()
    assert len(aligned) == 5 and all(a["p_a"].shape == aligned[0]["p_a"].shape for a in aligned)
    nominal = learned.nominal()
    assert nominal["spread_p_a"].shape == nominal["p_a"].shape
    assert [s["label"] for s in learned.segments()] == [
        "approach", "relative insertion", "transport", "absolute insertion", "release"]
    score = demo_set.score(learned)
    assert score["averaging_ratio"] <= 0.6
    assert score["segmentation_error_s"] <= 0.2
    assert score["limit_margin_deg"] >= 5.0
    assert score["manipulability"] >= score["manipulability_threshold"]
    assert score["limit_margin_deg"] > score["naive_limit_margin_deg"]
    # the learned skill misses the insertion points by millimetres to centimetres
    assert score["relative_insertion"]["relative_position_m"] < 0.05
    assert score["absolute_insertion"]["absolute_position_m"] < 0.05


def test_skill_file_and_dmp_are_readable(learned, tmp_path, demo_set):
    skill = json.loads(learned.skill_json())
    assert skill["format"] == "pbd-skill" and skill["format_version"] == learn.SKILL_FORMAT_VERSION
    assert len(skill["initial_configuration"]["q"]) == 15
    model = dmp.BimanualDmp.from_json(learned.dmp_json())
    r = learned.rollout(0.01)
    np.testing.assert_allclose(model.pose()[0], r["p_a"][0], atol=1e-12)
    demo_set.save(str(tmp_path))
    ev = learn.evaluate_skill(learned.skill_json(), str(tmp_path / "truth.json"))
    assert ev["labels_match"]
    bad = learned.skill_json().replace('"format_version": 1', '"format_version": 2', 1)
    with pytest.raises(ValueError, match="format version 2"):
        learn.evaluate_skill(bad, str(tmp_path / "truth.json"))


def test_task_matches_the_scene_geometry(demo_set):
    """The synthetic task's insertion points follow SceneParams and the plant's grasp."""
    from pbd_sim.scene import SceneParams
    from pbd_sim.plant import default_hold

    p = SceneParams()
    offset = default_hold(p.length_a).pos[0]  # TCP to the part frame along TCP x
    c = demo_set.canonical(100.0)
    k = int(round(c["boundaries"][3] * 100.0))  # the pause after the absolute insertion
    mouth = np.array([p.pedestal_pos[0], p.pedestal_pos[1], p.pedestal_top_z + p.length_a])
    np.testing.assert_allclose(c["p1"][k], mouth - [0, 0, offset], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(c["p2"][k] - c["p1"][k]), 2 * offset - p.depth, atol=1e-9)
    # over the table
    assert abs(c["p_a"][k][0] - p.table_pos[0]) < p.table_size[0]


def test_run_embedded_demo(tmp_path):
    out = tmp_path / "skill.json"
    r = learn.run_embedded_demo(output=str(out))
    assert os.path.exists(out)
    assert r["labels_match"] and r["limit_margin_deg"] >= 5.0
    assert 0.0 < r["absolute_insertion"]["absolute_position_m"] < 0.05


def test_skill_typed_access_edit_save_and_load(learned, tmp_path):
    import copy
    import pickle

    skill = learned.skill
    raw = json.loads(learned.skill_json())
    assert [s.label for s in skill.segments] == [s["label"] for s in raw["segments"]]
    assert skill.segment("release").t_start == raw["segments"][-1]["t_start"]
    with pytest.raises(KeyError, match="approach"):
        skill.segment("no such segment")
    assert [(g.arm, g.action, g.x) for g in skill.gripper] == [
        (g["arm"], g["action"], g["x"]) for g in raw["gripper"]]
    ic = skill.initial_configuration
    np.testing.assert_array_equal(ic.q, raw["initial_configuration"]["q"])
    assert list(ic.by_name()) == raw["initial_configuration"]["joint_names"]
    assert ic.posture.shape == (len(ic.posture_phases), 15)
    # the margin the configuration search kept (6 deg unless it had to fall back)
    assert ic.search_margin_deg == raw["initial_configuration"]["search_margin_deg"]
    assert ic.search_margin_deg in (6.0, 3.0, 0.0)
    assert skill.spread["p_a"].shape == (len(raw["spread"]["phase"]), 3)
    assert skill.provenance["robot"] == raw["provenance"]["robot"]
    assert skill.tau == pytest.approx(skill.dmp.tau) and not skill.is_refined

    # an edit that keeps the file valid is stored, saved and read back
    r = skill.refinement
    r.nu, r.cycles = dmp.PhaseSignal.constant(1.5), 4
    skill.refinement = r
    assert skill.is_refined and "cycles=4" in repr(skill)
    path = tmp_path / "refined.json"
    skill.save(path)
    back = learn.load_skill(path)
    assert back.refinement.cycles == 4
    np.testing.assert_allclose(back.refinement.nu.eval(0.4), [1.5], atol=1e-9)
    assert json.loads(path.read_text())["refinement"]["cycles"] == 4
    # one that would not is refused, naming the field, and changes nothing
    r.force = dmp.PhaseSignal.constant(1.0)
    with pytest.raises(ValueError, match="refinement.force: 1 dimensions, expected 12"):
        skill.refinement = r
    assert skill.refinement.force is None
    for twin in (pickle.loads(pickle.dumps(skill)), copy.deepcopy(skill), learn.Skill.from_json(skill.to_json())):
        assert twin.to_json() == skill.to_json()
    with pytest.raises(ValueError, match="nope.json"):
        learn.load_skill(tmp_path / "nope.json")
