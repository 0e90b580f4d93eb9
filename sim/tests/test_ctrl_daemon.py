"""Cross-process tests of the controller daemon `pbd-ctrl run` against the MuJoCo plant (and a
scripted fake plant for the fault cases). MCAP logs are read back with `pbd.log.read_mcap`."""

from __future__ import annotations

import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from pbd_sim.ipc import PlantEndpoint
from pbd_sim.plant import DEFAULT_Q0, default_hold
from pbd_sim.scene import SceneParams
from pbd_sim.wire import LAYOUT_VERSION, LWR_JOINT_NAMES, PlantState, joint_names_hash

pbd_log = pytest.importorskip("pbd.log")
quat = pytest.importorskip("pbd.quat")

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PY = sys.executable
MODE_HOLD, MODE_PLAY = 1, 3
EV = {"started": 1, "timeout": 10, "wrong_seq": 11, "bad_state": 12, "safe_hold": 13, "recovered": 14, "stopped": 30}


def run_ctrl(pbd_ctrl, args, timeout=120):
    try:
        p = subprocess.run([pbd_ctrl, "run", *args], cwd=REPO, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:  # say where it stood (the child was killed)
        raise AssertionError(f"pbd-ctrl run {args} timed out\nstdout:{e.stdout}\nstderr:{e.stderr}") from None
    line = next((x for x in p.stdout.splitlines() if x.startswith('{"pbd_ctrl"')), None)
    assert line is not None, f"exit {p.returncode}\nstdout:{p.stdout}\nstderr:{p.stderr}"
    return p, json.loads(line)["pbd_ctrl"]


def events(log):
    e = log["/pbd/events"]
    return list(zip(e["kind"].tolist(), e["value"].tolist(), e["seq"].tolist()))


def test_hold_drift_under_gravity(pbd_ctrl, prefix, tmp_path):
    """Hold (gravity + payload compensation, joint damping) for 10 s simulated with the tubes
    in the hands: TCP drift <= 1 mm."""
    cfg = tmp_path / "hold.toml"
    cfg.write_text('mode = "hold"\n[payload]\nleft_mass = 0.15\nleft_com = [0.04, 0.0, 0.0]\n'
                   "right_mass = 0.12\nright_com = [0.04, 0.0, 0.0]\n")
    log = tmp_path / "hold.mcap"
    _, s = run_ctrl(pbd_ctrl, ["--config", str(cfg), "--duration", "10", "--prefix", prefix, "--log", str(log)])
    assert s["ended_by"] == "plant-finished" and s["faults"] == 0 and s["ticks"] == 20000
    r = pbd_log.read_mcap(str(log))["/pbd/reference"]
    drift = max(np.linalg.norm(r[k] - r[k][0], axis=1).max() for k in ("tcp_left", "tcp_right"))
    print(f"hold drift over 10 s: {drift * 1e3:.4f} mm; compute p99 {s['compute']['p99_us']} us")
    assert drift <= 1e-3


SCRIPT = """mode = "script"
[payload]
left_mass = 0.15
left_com = [0.04, 0.0, 0.0]
right_mass = 0.12
right_com = [0.04, 0.0, 0.0]
[[script]]
duration = 0.4
right_pos = [0.45, -0.17, 0.97]
[[script]]
duration = 0.4
left_pos = [0.46, 0.15, 0.94]
"""


def test_lockstep_runs_are_bit_identical(pbd_ctrl, prefix, tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(SCRIPT)
    logs = []
    for i in range(2):
        log = tmp_path / f"run{i}.mcap"
        _, s = run_ctrl(pbd_ctrl, ["--config", str(cfg), "--duration", "1", "--prefix", f"{prefix}-{i}", "--log", str(log)])
        assert s["ended_by"] == "plant-finished" and s["log_dropped"] == 0
        logs.append(pbd_log.read_mcap(str(log)))
    for topic in ("/pbd/state", "/pbd/command", "/pbd/reference"):
        a, b = logs[0][topic], logs[1][topic]
        assert len(a["seq"]) == 2000
        for k in a:
            assert a[k].tobytes() == b[k].tobytes(), f"{topic}.{k} differs"


def test_demo_assembly_succeeds(tmp_path, pbd_ctrl):
    """`make demo` v1: the scripted bi-manual assembly under Cartesian impedance meets the
    ground-truth success criteria; free-space tracking RMS TCP error <= 2 mm."""
    p = subprocess.run([PY, os.path.join(REPO, "examples", "demo_assembly.py"), "--binary", pbd_ctrl, "--out", str(tmp_path),
                        "--prefix", f"pbd-test/demo-{os.getpid()}"], cwd=REPO, capture_output=True, text=True, timeout=180)
    print(p.stdout)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "success = True" in p.stdout
    log = pbd_log.read_mcap(str(tmp_path / "demo.mcap"))
    r = log["/pbd/reference"]
    err = r["tracking_error"][r["mode"] == 3]
    rms = float(np.sqrt(np.mean(err**2)))
    print(f"demo tracking RMS {rms * 1e3:.3f} mm")
    assert rms <= 2e-3
    assert not any(k in (EV["timeout"], EV["bad_state"], EV["wrong_seq"]) for k, _, _ in events(log))
    check_ros2_profile(tmp_path / "demo.mcap", log)


def check_ros2_profile(path, log):
    """Every channel of a log decodes with the standard ROS 2 decoder (`mcap-ros2-support`),
    `/robot_description` holds the URDF, `/joint_states` names the joints, `/tf` is a complete
    tree over the URDF's links plus both tubes, chaining it reproduces the controller's TCP
    position (`/pbd/reference`), `/parts` draws the tubes; the scenario is in the metadata."""
    import xml.etree.ElementTree as ET

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from pbd_sim.wire import LWR_JOINT_NAMES as JOINT_NAMES

    decoded, urdf, tf, joint_states, parts = {}, None, [], [], {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        assert "mode" in {m.name: m for m in reader.iter_metadata()}["scenario"].metadata["toml"]
        for schema, channel, message, msg in reader.iter_decoded_messages():
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
            if channel.topic == "/robot_description":
                urdf = msg.data
            elif channel.topic == "/tf":
                tf.append((message.log_time, msg))
            elif channel.topic == "/joint_states":
                joint_states.append(msg)
            elif channel.topic == "/parts":
                parts = {m.header.frame_id: m for m in msg.markers}
        chunks = {c.compression for c in reader.get_summary().chunk_indexes}
    assert chunks == {"zstd"}
    assert {"/robot_description", "/tf", "/joint_states", "/left_wrist/wrench", "/right_wrist/wrench", "/parts",
            "/pbd/state", "/pbd/reference", "/pbd/events"} <= set(decoded)
    # the tubes drawn as cylinders of the scene's size, locked to their frames
    sp = SceneParams()
    for frame, radius, length in (("tube_a", sp.r_bore + sp.wall, sp.length_a), ("tube_b", sp.r_b, sp.length_b)):
        m = parts[frame]
        assert m.frame_locked and m.type == 3
        np.testing.assert_allclose([m.scale.x, m.scale.z, m.pose.position.z], [2 * radius, length, -length / 2])
    assert list(joint_states[-1].name) == list(JOINT_NAMES) and len(joint_states[-1].position) == len(JOINT_NAMES)
    links = {link.get("name") for link in ET.fromstring(urdf).iter("link")}
    stamp, last = tf[-1]
    parent = {t.child_frame_id: t.header.frame_id for t in last.transforms}
    roots = {p for p in parent.values() if p not in parent}
    assert len(roots) == 1 and set(parent) | roots == links | {"tube_a", "tube_b"}

    def world(msg, frame):  # position and rotation matrix of `frame` in the root
        if frame in roots:
            return np.zeros(3), np.eye(3)
        t = next(t for t in msg.transforms if t.child_frame_id == frame)
        p0, r0 = world(msg, t.header.frame_id)
        v, q = t.transform.translation, t.transform.rotation
        return p0 + r0 @ [v.x, v.y, v.z], r0 @ quat.to_rotation_matrix([q.w, q.x, q.y, q.z])

    ref = log["/pbd/reference"]
    k = int(np.argmin(abs(ref["log_time"] - stamp * 1e-9)))
    np.testing.assert_allclose(world(last, "left_tcp")[0], ref["tcp_left"][k], atol=1e-9)
    # while held, tube A sits where the plant's nominal grasp puts it
    first = tf[0][1]
    hold = default_hold(SceneParams().length_a)
    p_tcp, r_tcp = world(first, "left_tcp")
    p_tube, r_tube = world(first, "tube_a")
    np.testing.assert_allclose(p_tube, p_tcp + r_tcp @ hold.pos, atol=1e-9)
    np.testing.assert_allclose(r_tube, r_tcp @ quat.to_rotation_matrix(hold.quat), atol=1e-9)


class FakePlant:
    """Publishes hand-made states and checks that each command answers its state."""

    def __init__(self, prefix):
        self.ep = PlantEndpoint(prefix, node_name="fake-plant")
        self.ep.wait_for_controller(30.0)
        self.st = PlantState()
        self.st.layout_version = LAYOUT_VERSION
        self.st.n_joints = len(LWR_JOINT_NAMES)
        self.st.joint_names_hash = joint_names_hash(LWR_JOINT_NAMES)
        self.seq = 0

    def tick(self, q=None, seq=None):
        st = self.st
        st.seq = self.seq if seq is None else seq
        st.sim_time = 0.0005 * self.seq
        for i, v in enumerate(DEFAULT_Q0 if q is None else q):
            st.q[i] = v
        self.ep.publish(st)
        cmd = self.ep.receive(5.0)
        assert cmd.seq == st.seq
        self.seq = st.seq + 1
        return int(cmd.mode)


def start_daemon(pbd_ctrl, prefix, log, extra=""):
    cfg = os.path.join(os.path.dirname(log), "fault.toml")
    with open(cfg, "w") as f:
        f.write('mode = "cartesian"\n[plant]\nspawn = false\n[watchdog]\ntimeout_ticks = 4\nrecover_ticks = 20\n' + extra)
    return subprocess.Popen([pbd_ctrl, "run", "--config", cfg, "--prefix", prefix, "--log", log], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def stop_daemon(proc):
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, out + err
    return json.loads(next(x for x in out.splitlines() if x.startswith('{"pbd_ctrl"')))["pbd_ctrl"]


def test_nan_state_and_wrong_sequence_give_safe_hold(pbd_ctrl, prefix, tmp_path):
    log = str(tmp_path / "fault.mcap")
    proc = start_daemon(pbd_ctrl, prefix, log)
    try:
        plant = FakePlant(prefix)
        modes = [plant.tick() for _ in range(50)]
        assert modes[-1] == MODE_PLAY
        q = list(DEFAULT_Q0)
        q[3] = math.nan
        assert plant.tick(q=q) == MODE_HOLD  # the very tick of the bad state
        after = [plant.tick() for _ in range(40)]
        assert after[0] == MODE_HOLD and after[-1] == MODE_PLAY  # recovers after 20 healthy states
        q[3] = 50.0  # out of range
        assert plant.tick(q=q) == MODE_HOLD
        [plant.tick() for _ in range(30)]
        assert plant.tick(seq=plant.seq + 7) == MODE_HOLD  # sequence jump
        tail = [plant.tick() for _ in range(30)]
        assert tail[-1] == MODE_PLAY
        plant.ep.close()
    finally:
        s = stop_daemon(proc)
    ev = events(pbd_log.read_mcap(log))
    kinds = [k for k, _, _ in ev]
    assert kinds.count(EV["bad_state"]) == 2 and kinds.count(EV["wrong_seq"]) == 1
    assert kinds.count(EV["safe_hold"]) == 3 and kinds.count(EV["recovered"]) == 3
    assert (EV["bad_state"], 3.0, 50) in ev  # joint index 3, at seq 50
    assert s["faults"] >= 3


def test_plant_killed_then_restarted(pbd_ctrl, prefix, tmp_path):
    """Kill the plant mid-run: silence -> safe hold (logged); a new plant: control resumes
    (the plant checks every command's seq); the log is finalised on SIGINT and readable."""
    log = str(tmp_path / "kill.mcap")
    proc = start_daemon(pbd_ctrl, prefix, log)
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "sim"))
    try:
        a = subprocess.Popen([PY, "-m", "pbd_sim", "--prefix", prefix, "--duration", "30"], cwd=REPO, env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        time.sleep(4.0)
        a.send_signal(signal.SIGKILL)
        a.wait(10)
        time.sleep(0.5)
        b = subprocess.run([PY, "-m", "pbd_sim", "--prefix", prefix, "--duration", "1"], cwd=REPO, env=env,
                           capture_output=True, text=True, timeout=120)
        res = json.loads(b.stdout.strip().splitlines()[-1])
        assert res["error"] is None and res["ticks_done"] == 2000, b.stdout + b.stderr
    finally:
        s = stop_daemon(proc)
    d = pbd_log.read_mcap(log)  # finalised: no truncation allowed
    ev = events(d)
    kinds = [k for k, _, _ in ev]
    assert EV["timeout"] in kinds and EV["safe_hold"] in kinds and EV["recovered"] in kinds
    i_to = kinds.index(EV["timeout"])
    assert EV["safe_hold"] in kinds[i_to:i_to + 3]
    cmd = d["/pbd/command"]
    seq = cmd["seq"]
    restart = int(np.where(np.diff(seq.astype(np.int64)) < 0)[0][0]) + 1
    # the new plant's first commands are safe hold, then control resumes
    assert cmd["mode"][restart] == MODE_HOLD and cmd["mode"][-1] == MODE_PLAY
    assert s["ended_by"] == "signal"


def ctl(pbd_ctrl, prefix, *args):
    p = subprocess.run([pbd_ctrl, "ctl", "--prefix", prefix, *args], cwd=REPO, capture_output=True, text=True, timeout=30)
    return p.returncode, (json.loads(p.stdout) if p.stdout.strip() else None), p.stderr


def test_control_service(pbd_ctrl, prefix, tmp_path):
    """Status, load a reference, switch mode, bad requests rejected, stop."""
    log = str(tmp_path / "svc.mcap")
    proc = start_daemon(pbd_ctrl, prefix, log)
    ref = tmp_path / "ref.toml"
    ref.write_text("[[script]]\nduration = 0.05\nright_pos = [0.45, -0.17, 0.97]\n")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[script]]\nduration = -1\n")
    try:
        # before the first state: a mode with nothing to run is refused (error 6), not
        # acknowledged and ignored
        t0 = time.monotonic()
        while ctl(pbd_ctrl, prefix, "status")[1] is None and time.monotonic() - t0 < 10.0:
            time.sleep(0.05)  # the service is up
        for m in ("script", "dmp", "teach", "play"):
            rc, st, err = ctl(pbd_ctrl, prefix, "mode", m)
            assert rc != 0 and st is not None and not st["ok"] and st["error"] == "not-available" and "nothing to run" in st["reason"], (m, st, err)
        plant = FakePlant(prefix)
        for _ in range(100):
            plant.tick()
        rc, st, _ = ctl(pbd_ctrl, prefix, "mode", "dmp")
        assert rc != 0 and st["error"] == "not-available" and st["error_code"] == 6
        rc, st, err = ctl(pbd_ctrl, prefix, "status")
        assert rc == 0 and st["ok"] and st["mode"] == "cartesian" and st["mode_code"] == 5 and st["ticks"] >= 64, err
        assert ctl(pbd_ctrl, prefix, "load", str(ref))[0] == 0
        rc, st, _ = ctl(pbd_ctrl, prefix, "load", str(bad))
        assert rc != 0 and st["error"] == "bad-file" and str(bad) in st["reason"], st
        rc, st, _ = ctl(pbd_ctrl, prefix, "load", "/dev/zero")  # read up to 64 MiB, refused
        assert rc != 0 and st["error"] == "bad-file"
        rc, _, err = ctl(pbd_ctrl, prefix, "mode", "fly")
        assert rc == 2 and "unknown mode" in err
        rc, st, _ = ctl(pbd_ctrl, prefix, "mode", "script")
        assert rc == 0
        for _ in range(300):
            plant.tick()
        rc, st, _ = ctl(pbd_ctrl, prefix, "status")
        assert st["mode"] == "script" and st["script_done"]
        assert ctl(pbd_ctrl, prefix, "gripper", "open", "close")[0] == 0
        for _ in range(100):
            plant.tick()
        assert tuple(plant.ep.receive.__self__._cmd.gripper_cmd) == (0, 1)
        assert ctl(pbd_ctrl, prefix, "stop")[0] == 0
        for _ in range(200):  # the loop stops within 64 ticks
            try:
                plant.tick()
            except Exception:
                break
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 0, out + err
        assert '"ended_by":"stop-request"' in out
        plant.ep.close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    kinds = [k for k, _, _ in events(pbd_log.read_mcap(log))]
    assert kinds.count(5) >= 4  # service requests logged


def test_status_and_stop_while_the_plant_is_stalled(pbd_ctrl, prefix, tmp_path):
    """A stalled plant: `ctl status` says safe hold (not the last healthy snapshot) and `ctl
    stop` ends the run without the plant coming back."""
    proc = start_daemon(pbd_ctrl, prefix, str(tmp_path / "stall.mcap"))
    try:
        plant = FakePlant(prefix)
        for _ in range(200):  # healthy: the last snapshot before the stall says no safe hold
            assert plant.tick() != MODE_HOLD
        time.sleep(0.5)  # the plant stalls (watchdog: 4 ticks)
        rc, st, _ = ctl(pbd_ctrl, prefix, "status")
        assert rc == 0 and st["safe_hold"], st
        t0 = time.monotonic()
        assert ctl(pbd_ctrl, prefix, "stop")[0] == 0
        out, err = proc.communicate(timeout=20)
        assert time.monotonic() - t0 < 2.0
        assert proc.returncode == 0 and '"ended_by":"stop-request"' in out, out + err
        plant.ep.close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_bad_config_is_a_typed_error(pbd_ctrl, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[gains]\nk_pos = 'stiff'\n")
    p = subprocess.run([pbd_ctrl, "run", "--config", str(cfg)], cwd=REPO, capture_output=True, text=True, timeout=30)
    assert p.returncode == 1 and "k_pos" in p.stderr and "panicked" not in p.stderr  # a failure
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr  # one line naming what and where
    p = subprocess.run([pbd_ctrl, "run", "--mode", "fly"], cwd=REPO, capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "unknown mode" in p.stderr  # a usage error


def test_cli_help_version_and_unknown_options(pbd_ctrl):
    """--help and --version exit 0 on stdout for the binary and every subcommand; unknown
    options and missing values are usage errors (exit 2)."""
    pbd_learn = str(pathlib.Path(pbd_ctrl).with_name("pbd-learn"))
    for exe, subs in ((pbd_ctrl, ["run", "ctl", "wire-layout", "echo-hold", "completions"]),
                      (pbd_learn, ["observe", "generate", "evaluate", "demo", "completions"])):
        for args in (["--help"], ["--version"], *[[s, "--help"] for s in subs]):
            p = subprocess.run([exe, *args], capture_output=True, text=True, timeout=30)
            assert p.returncode == 0 and p.stdout.strip() and not p.stderr, (exe, args, p.stderr)
        for args in (["--frobnicate"], [subs[0], "--frobnicate", "3"], ["completions", "tcsh"]):
            p = subprocess.run([exe, *args], capture_output=True, text=True, timeout=30)
            assert p.returncode == 2 and "error" in p.stderr, (exe, args, p.returncode, p.stderr)
        p = subprocess.run([exe, "completions", "bash"], capture_output=True, text=True, timeout=30)
        assert p.returncode == 0 and "complete" in p.stdout
    p = subprocess.run([pbd_learn, "observe", "data/demos"], cwd=REPO, capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "--output" in p.stderr  # -o is required, no ./skill.json behind the user's back
    p = subprocess.run([pbd_learn, "observe", "data/demos", "-o", "/tmp/x.json", "--qiet"], cwd=REPO,
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "--quiet" in p.stderr  # a typo is refused, with the suggestion


def test_a_plant_that_exits_at_once_is_noticed_at_once(pbd_ctrl, prefix, tmp_path):
    cfg = tmp_path / "dead.toml"
    cfg.write_text(f'[plant]\ncommand = ["{PY}", "-c", "import sys; sys.exit(3)"]\nprefix = "{prefix}"\n'
                   "[loop]\nstartup_timeout_s = 60.0\n")
    t0 = time.monotonic()
    p = subprocess.run([pbd_ctrl, "run", "--config", str(cfg)], cwd=REPO, capture_output=True, text=True, timeout=60)
    took = time.monotonic() - t0
    assert p.returncode == 1 and '"ended_by":"plant-exited-at-start"' in p.stdout, (p.stdout, p.stderr)
    assert "exit status: 3" in p.stderr
    assert took < 5.0, f"noticed after {took:.1f} s (start-up timeout 60 s)"


# a plant that stops early (half its ticks, as --stop-after-release does), closes its ports and
# takes 0.5 s (1000 ticks, five times the watchdog's silence) before it exits
LINGERING_PLANT = (
    "import sys, time; import pbd_sim.__main__ as m; run = m.run_lockstep; "
    "m.run_lockstep = lambda plant, ep, ticks, **kw: run(plant, ep, ticks // 2, **kw); "
    "rc = m.main(sys.argv[1:]); time.sleep(0.5); sys.exit(rc)"
)


def test_a_plant_that_ends_early_ends_the_run_without_a_fault(pbd_ctrl, prefix, tmp_path):
    """The silence after a plant's last state, once it has closed its ports, is the end of the
    run (plant-finished), not a watchdog fault, however long the plant then takes to exit."""
    cfg = tmp_path / "early.toml"
    cfg.write_text(f'mode = "hold"\n[plant]\ncommand = ["{PY}", "-c", "{LINGERING_PLANT}"]\nprefix = "{prefix}"\n')
    log = tmp_path / "early.mcap"
    p, s = run_ctrl(pbd_ctrl, ["--config", str(cfg), "--duration", "1", "--log", str(log)])
    assert s["ended_by"] == "plant-finished" and s["faults"] == 0 and s["ticks"] == 1000, (s, p.stderr)
    assert not [e for e in events(pbd_log.read_mcap(str(log))) if e[0] == EV["timeout"]]


def test_dmp_reference_tracking(pbd_ctrl, prefix, tmp_path):
    """Mode `dmp`: a BimanualDmp (fitted here to a relative motion from the start pose: B
    20 mm towards A) played through the bi-manual impedance law; the TCPs follow it."""
    import mujoco
    from pbd import dmp, dualarm
    from pbd_sim.plant import Plant

    plant = Plant()
    d = plant.data
    poses = [(d.xpos[plant.tcp_body[a]].copy(), d.xquat[plant.tcp_body[a]].copy()) for a in ("left", "right")]
    p_a, q_a, p_r, q_r = (np.asarray(x) for x in dualarm.absolute_relative(*poses[0], *poses[1]))
    t = np.linspace(0.0, 1.0, 501)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    u = p_r / np.linalg.norm(p_r)
    rel = p_r[None, :] - 0.02 * s[:, None] * u[None, :]
    n = len(t)
    skill = dmp.BimanualDmp.fit(t, np.tile(p_a, (n, 1)), np.tile(q_a, (n, 1)), rel, np.tile(q_r, (n, 1)))
    path = tmp_path / "skill.json"
    skill.save(str(path))
    cfg = tmp_path / "dmp.toml"
    cfg.write_text(f'mode = "dmp"\n[dmp]\npath = "{path}"\nnu = 1.0\n[payload]\nleft_mass = 0.15\n'
                   "left_com = [0.04, 0.0, 0.0]\nright_mass = 0.12\nright_com = [0.04, 0.0, 0.0]\n")
    log = tmp_path / "dmp.mcap"
    _, summ = run_ctrl(pbd_ctrl, ["--config", str(cfg), "--duration", "1.5", "--prefix", prefix, "--log", str(log)])
    assert summ["ended_by"] == "plant-finished" and summ["faults"] == 0
    r = pbd_log.read_mcap(str(log))["/pbd/reference"]
    assert r["phase"][0] > 0.99 and r["phase"][-1] < 0.2  # the phase ran down
    # the absolute pose stays: each TCP moves half of the 20 mm relative motion
    moved = [np.linalg.norm(r[k][-1] - r[k][0]) for k in ("tcp_left", "tcp_right")]
    print(f"dmp: tracking rms {summ['tracking_rms_mm']:.3f} mm, TCPs moved {np.round(np.array(moved) * 1e3, 2)} mm")
    assert all(0.008 < m < 0.012 for m in moved)
    assert summ["tracking_rms_mm"] <= 2.0
    del mujoco


def _plant_pid(proc) -> int:
    for line in proc.stderr:
        if "plant pid" in line:
            return int(line.rsplit(" ", 1)[1])
    raise AssertionError("no plant pid line")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is not alive either (reaped by its parent or by init)
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_sigterm_finalises_log_and_reaps_plant_sigkill_leaves_no_orphan(pbd_ctrl, prefix, tmp_path):
    log = tmp_path / "term.mcap"
    args = [pbd_ctrl, "run", "--mode", "hold", "--duration", "60", "--prefix", prefix]
    a = subprocess.Popen([*args, "--log", str(log)], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    pid = _plant_pid(a)
    time.sleep(2.0)
    a.send_signal(signal.SIGTERM)
    out, _ = a.communicate(timeout=20)
    assert a.returncode == 0 and '"ended_by":"signal"' in out
    assert not _alive(pid), "plant left running after SIGTERM"
    d = pbd_log.read_mcap(str(log))  # finalised, not truncated
    assert len(d["/pbd/state"]["seq"]) > 100 and EV["stopped"] in d["/pbd/events"]["kind"].tolist()
    # SIGKILL: the plant child dies with the daemon (PR_SET_PDEATHSIG), no orphan
    b = subprocess.Popen([*args, "--log", str(tmp_path / "kill.mcap")], cwd=REPO, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    pid = _plant_pid(b)
    time.sleep(2.0)
    b.kill()
    b.wait(10)
    t0 = time.monotonic()
    while _alive(pid) and time.monotonic() - t0 < 5.0:
        time.sleep(0.05)
    assert not _alive(pid), "plant orphaned by a SIGKILLed daemon"
    # the next daemon on the same services cleans the dead nodes' resources and runs normally
    c = subprocess.run([*args[:5], "0.5", *args[6:], "--log", ""], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert c.returncode == 0, c.stderr
    found = int(c.stderr.split("pbd-ctrl run: ")[1].split(" dead iceoryx2 nodes found")[0])
    remain = int(c.stderr.split(" failed, ")[1].split(" remain")[0])
    # the killed daemon's and plant's nodes are found dead (>= 2, unless another iceoryx2 process
    # on this machine created a node in between and cleaned them first); none remain
    print(f"dead nodes found at start: {found}, remaining after connect: {remain}")
    assert remain == 0, c.stderr
    assert '"ended_by":"plant-finished"' in c.stdout


def test_the_loop_period_is_the_plant_timestep(pbd_ctrl, prefix, tmp_path):
    """loop.period_us reaches the spawned plant: at 1 ms a simulated second is 1000 ticks (the
    plant stepped 0.5 ms per tick before, so a script ran twice as fast as configured)."""
    cfg = tmp_path / "period.toml"
    cfg.write_text('mode = "hold"\n[loop]\nperiod_us = 1000\n')
    p, s = run_ctrl(pbd_ctrl, ["--config", str(cfg), "--duration", "1", "--prefix", prefix, "--log", ""])
    assert s["ticks"] == 1000 and abs(s["sim_s"] - 1.0) < 2e-3, s
    assert "timestep 1 ms" in p.stderr  # the plant says its contacts are tuned for 0.5 ms


def test_a_second_daemon_on_the_same_prefix_is_refused(pbd_ctrl, prefix, tmp_path):
    first = subprocess.Popen([pbd_ctrl, "run", "--mode", "hold", "--duration", "4", "--paced", "--prefix", prefix,
                              "--log", str(tmp_path / "first.mcap")], cwd=REPO, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    _plant_pid(first)
    time.sleep(1.0)
    second = subprocess.run([pbd_ctrl, "run", "--mode", "hold", "--duration", "1", "--prefix", prefix, "--log", ""],
                            cwd=REPO, capture_output=True, text=True, timeout=30)
    assert second.returncode == 1 and "a second pbd-ctrl on this prefix" in second.stderr, second.stderr
    out, err = first.communicate(timeout=30)
    assert first.returncode == 0 and '"ended_by":"plant-finished"' in out, err
    assert '"faults":0' in out


def test_sigterm_and_sigint_end_the_daemon_within_a_second(pbd_ctrl, prefix, tmp_path):
    """A termination request is seen on the tick it arrives (the loop reads the handler's flag
    every tick), lockstep and paced, whenever it comes: each try ends with ``signal`` within
    1 s, the plant reaped."""
    import random

    rng = random.Random(7)
    took = []
    for k in range(8):
        paced = k % 4 == 3
        args = [pbd_ctrl, "run", "--mode", "hold", "--duration", "60", "--prefix", f"{prefix}-sig{k}",
                "--log", str(tmp_path / f"sig{k}.mcap"), *(["--paced"] if paced else [])]
        p = subprocess.Popen(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        pid = _plant_pid(p)
        time.sleep(1.0 + rng.random())
        t0 = time.monotonic()
        p.send_signal(signal.SIGTERM if k % 2 == 0 else signal.SIGINT)
        out, err = p.communicate(timeout=20)
        took.append(time.monotonic() - t0)
        assert p.returncode == 0 and '"ended_by":"signal"' in out, (out, err)
        assert not _alive(pid), "plant left running"
        assert len(pbd_log.read_mcap(str(tmp_path / f"sig{k}.mcap"))["/pbd/state"]["seq"]) > 100
    print("signal to exit [s]:", [round(t, 3) for t in took])
    assert max(took) < 1.0, took


def test_paced_mode_falls_back_cleanly_without_privileges(pbd_ctrl, prefix, tmp_path):
    """--paced without CAP_SYS_NICE / CAP_IPC_LOCK: clear warnings, normal scheduling, the run
    completes at ~2 kHz wall clock with jitter and overruns reported."""
    import shutil

    if shutil.which("setpriv") is None:
        pytest.skip("setpriv not available")
    log = tmp_path / "paced.mcap"
    cmd = (f"ulimit -l 64; ulimit -r 0; exec {pbd_ctrl} run --paced --mode hold --duration 1 --prefix {prefix} "
           f"--log {log}")
    p = subprocess.run(["setpriv", "--bounding-set", "-sys_nice,-ipc_lock", "--inh-caps", "-sys_nice,-ipc_lock",
                        "bash", "-c", cmd], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert "warning: SCHED_FIFO" in p.stderr and "warning: mlockall" in p.stderr
    s = json.loads(next(x for x in p.stdout.splitlines() if x.startswith('{"pbd_ctrl"')))["pbd_ctrl"]
    assert not s["sched_fifo"] and s["ticks"] == 2000 and s["jitter"]["count"] >= 1990
    assert 0.9 <= s["wall_s"] <= 3.0  # paced on the wall clock, not as fast as possible
    stats = pbd_log.read_mcap(str(log))["/pbd/loop_stats"]
    assert len(stats["seq"]) == 1 and stats["jitter_p99_us"][0] > 0.0
