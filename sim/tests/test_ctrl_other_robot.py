"""The closed loop on a second robot: `pbd-ctrl run` and the MuJoCo plant on
`models/bimanual_6dof.urdf` (two 6-joint arms, 12 joints against the LWR pair's 15, other joint
and frame names) in the bare scene: hold drift, Cartesian tracking, a DMP played through the
bi-manual impedance law, and a plant of another robot refused at start-up."""

from __future__ import annotations

import importlib.util
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

from pbd_sim.wire import joint_names_hash, urdf_joint_names

pbd_log = pytest.importorskip("pbd.log")

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
URDF = os.path.join(REPO, "models", "bimanual_6dof.urdf")


def _q_nominal() -> list[float]:
    spec = importlib.util.spec_from_file_location("gen_bimanual_6dof", os.path.join(REPO, "models", "gen_bimanual_6dof.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return list(mod.Q_NOMINAL)


Q_NOMINAL = _q_nominal()


def scenario(mode: str, extra: str = "") -> str:
    """A scenario of the 6-joint robot: its URDF and frames, the bare scene, started at (and
    homed to) its nominal configuration."""
    return (f'mode = "{mode}"\nurdf = "{URDF}"\ntool_frames = ["l_tool0", "r_tool0"]\n'
            f'[plant]\nargs = ["--scene", "bare", "--q0", "{json.dumps(Q_NOMINAL)}"]\n'
            f"[gains]\nhome = {json.dumps(Q_NOMINAL)}\n"
            '[payload]\nsensor_frames = ["l_wrist_ft", "r_wrist_ft"]\n' + extra)


def run(pbd_ctrl, tmp_path, name: str, text: str, duration: float, prefix: str):
    cfg, log = tmp_path / f"{name}.toml", tmp_path / f"{name}.mcap"
    cfg.write_text(text)
    p = subprocess.run([pbd_ctrl, "run", "--config", str(cfg), "--duration", str(duration), "--prefix", prefix,
                        "--log", str(log)], cwd=REPO, capture_output=True, text=True, timeout=120)
    line = next((x for x in p.stdout.splitlines() if x.startswith('{"pbd_ctrl"')), None)
    assert line is not None, f"exit {p.returncode}\nstdout:{p.stdout}\nstderr:{p.stderr}"
    summary = json.loads(line)["pbd_ctrl"]
    assert summary["ended_by"] == "plant-finished" and summary["faults"] == 0, (summary, p.stderr)
    return summary, pbd_log.read_mcap(str(log))


def test_hold_on_a_12_joint_robot(pbd_ctrl, prefix, tmp_path):
    """`examples/scenario_6dof.toml` as shipped (hold: gravity compensation of the controller's
    own model of the 6-joint pair, joint damping) for 3 s simulated: both TCPs drift <= 1 mm;
    the states carry that robot's joint count and names."""
    example = pathlib.Path(REPO, "examples", "scenario_6dof.toml").read_text()
    s, log = run(pbd_ctrl, tmp_path, "hold", example, 3.0, prefix)
    assert s["ticks"] == 6000
    st = log["/pbd/state"]
    assert set(st["n_joints"].tolist()) == {12}
    assert set(st["joint_names_hash"].tolist()) == {joint_names_hash(urdf_joint_names(URDF))}
    assert np.all(st["q"][:, 12:] == 0.0)
    r = log["/pbd/reference"]
    drift = max(np.linalg.norm(r[k] - r[k][0], axis=1).max() for k in ("tcp_left", "tcp_right"))
    print(f"6-dof hold drift over 3 s: {drift * 1e3:.4f} mm")
    assert drift <= 1e-3
    # the ROS 2 topics name this robot's joints and frames, and hold no tubes ([log] parts)
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    with open(tmp_path / "hold.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = {c.topic for c in reader.get_summary().channels.values()}
        _, _, _, joints = next(reader.iter_decoded_messages(topics=["/joint_states"]))
        _, _, _, tf = next(reader.iter_decoded_messages(topics=["/tf"]))
    assert "/parts" not in topics and {"/joint_states", "/tf", "/left_wrist/wrench"} <= topics
    assert list(joints.name) == urdf_joint_names(URDF) and len(joints.position) == 12
    frames = {t.child_frame_id for t in tf.transforms}
    assert {"l_tool0", "r_tool0", "l_wrist_ft"} <= frames and not frames & {"tube_a", "tube_b"}


def test_cartesian_tracking_on_a_12_joint_robot(pbd_ctrl, prefix, tmp_path):
    """Mode script (the bi-manual impedance law, eq. 28-32, on a minimum-jerk Cartesian
    reference): both tools 60 mm forward and 40 mm up in 1 s, then held; tracking error <= 3 mm
    while moving, each TCP within 1 mm of its target at the end."""
    left, right = np.array([0.45, 0.075, 0.75]), np.array([0.45, -0.075, 0.75])
    move = np.array([0.06, 0.0, 0.04])
    seg = (f"[[script]]\nduration = 1.0\nleft_pos = {json.dumps((left + move).tolist())}\n"
           f"right_pos = {json.dumps((right + move).tolist())}\n[[script]]\nduration = 1.0\n")
    s, log = run(pbd_ctrl, tmp_path, "script", scenario("script", seg), 2.0, prefix)
    r = log["/pbd/reference"]
    err = r["tracking_error"]
    final = [np.linalg.norm(r[k][-1] - p) for k, p in (("tcp_left", left + move), ("tcp_right", right + move))]
    print(f"6-dof script: tracking error max {err.max() * 1e3:.3f} mm, rms {s['tracking_rms_mm']:.3f} mm, "
          f"final error {np.round(np.array(final) * 1e3, 3)} mm")
    assert np.linalg.norm(r["tcp_left"][0] - left) < 1e-3 and np.linalg.norm(r["tcp_right"][0] - right) < 1e-3
    assert err.max() <= 3e-3
    assert max(final) <= 1e-3


def test_dmp_on_a_12_joint_robot(pbd_ctrl, prefix, tmp_path):
    """Mode dmp: a BimanualDmp fitted here (the absolute pose 50 mm to the side, the relative
    pose closing by 30 mm, minimum jerk over 1 s) played on the 6-joint pair: the phase runs
    down, the TCPs end where the DMP does (<= 2 mm), tracking RMS <= 2 mm."""
    from pbd import dmp, dualarm
    from pbd_sim.plant import Plant, PlantConfig

    plant = Plant(PlantConfig(urdf=URDF, scene_kind="bare", tool_frames=("l_tool0", "r_tool0"),
                              ft_frames=("l_wrist_ft", "r_wrist_ft"), q0=Q_NOMINAL))
    d = plant.data
    poses = [(d.xpos[plant.tcp_body[a]].copy(), d.xquat[plant.tcp_body[a]].copy()) for a in ("left", "right")]
    p_a, q_a, p_r, q_r = (np.asarray(x) for x in dualarm.absolute_relative(*poses[0], *poses[1]))
    t = np.linspace(0.0, 1.0, 501)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    u = p_r / np.linalg.norm(p_r)
    absolute = p_a[None, :] + 0.05 * s[:, None] * np.array([0.0, 1.0, 0.0])[None, :]
    relative = p_r[None, :] - 0.03 * s[:, None] * u[None, :]
    n = len(t)
    skill = dmp.BimanualDmp.fit(t, absolute, np.tile(q_a, (n, 1)), relative, np.tile(q_r, (n, 1)))
    path = tmp_path / "skill.json"
    skill.save(str(path))
    summ, log = run(pbd_ctrl, tmp_path, "dmp", scenario("dmp", f'[dmp]\npath = "{path}"\nnu = 1.0\n'), 1.5, prefix)
    r = log["/pbd/reference"]
    assert r["phase"][0] > 0.99 and r["phase"][-1] < 0.2
    want = dualarm.arms_from_absolute_relative(absolute[-1], q_a, relative[-1], q_r)
    final = [np.linalg.norm(r["tcp_left"][-1] - want[0]), np.linalg.norm(r["tcp_right"][-1] - want[2])]
    print(f"6-dof dmp: tracking rms {summ['tracking_rms_mm']:.3f} mm, final error {np.round(np.array(final) * 1e3, 3)} mm")
    assert max(final) <= 2e-3
    assert summ["tracking_rms_mm"] <= 2.0


def test_a_plant_of_another_robot_is_refused(pbd_ctrl, prefix, tmp_path):
    """The controller models the embedded LWR pair, the plant simulates the 6-joint robot: the
    run ends at the first state as `wrong-robot` (exit 1), naming both joint counts."""
    cfg = tmp_path / "wrong.toml"
    cfg.write_text(f'mode = "hold"\n[plant]\nargs = ["--urdf", "{URDF}", "--tool-frames", "l_tool0", "r_tool0", '
                   f'"--ft-frames", "l_wrist_ft", "r_wrist_ft", "--scene", "bare"]\n')
    p = subprocess.run([pbd_ctrl, "run", "--config", str(cfg), "--duration", "1", "--prefix", prefix],
                       cwd=REPO, capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and '"ended_by":"wrong-robot"' in p.stdout, (p.stdout, p.stderr)
    assert "12 joints" in p.stderr and "has 15" in p.stderr, p.stderr
