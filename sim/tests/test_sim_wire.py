"""The ctypes mirror agrees with the Rust wire contract (`pbd-ctrl wire-layout`)."""

import ctypes
import json
import subprocess

from pbd_sim import ipc, wire
from pbd_sim.plant import DEFAULT_URDF


def rust_layout(pbd_ctrl):
    out = subprocess.run([pbd_ctrl, "wire-layout"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def test_struct_sizes_offsets_and_type_names_agree(pbd_ctrl):
    rust = rust_layout(pbd_ctrl)
    py = wire.layout_dict()
    assert rust["layout_version"] == py["layout_version"] == wire.LAYOUT_VERSION
    assert rust["max_joints"] == py["max_joints"] == wire.MAX_JOINTS == 32
    # the default robot's wire order: names and order, not only the count
    assert rust["joint_names"] == wire.LWR_JOINT_NAMES == wire.urdf_joint_names(DEFAULT_URDF)
    for key in ("state", "command"):
        assert rust[key]["type_name"] == py[key]["type_name"]
        assert rust[key]["size"] == py[key]["size"], key
        assert rust[key]["align"] == py[key]["align"], key
        assert rust[key]["fields"] == py[key]["fields"], key
    # u64 x 6 + sim_time + 3 x 32 joint values + 2 wrenches; u64 x 6 + 32 torques
    assert ctypes.sizeof(wire.PlantState) == 8 * (6 + 1 + 3 * wire.MAX_JOINTS + 12) == 920
    assert ctypes.sizeof(wire.PlantCommand) == 8 * (6 + wire.MAX_JOINTS) == 304


def test_field_order_of_version_2():
    """Header first (the plant packs it with one struct), joint arrays sized MAX_JOINTS."""
    assert [f[0] for f in wire.PlantState._fields_] == [
        "seq", "layout_version", "n_joints", "joint_names_hash", "gripper_state", "sim_time",
        "q", "qdot", "tau_measured", "wrench_left", "wrench_right"]
    assert [f[0] for f in wire.PlantCommand._fields_] == [
        "seq", "layout_version", "n_joints", "mode", "gripper_cmd", "tau"]
    for cls, name in ((wire.PlantState, "q"), (wire.PlantState, "tau_measured"), (wire.PlantCommand, "tau")):
        assert dict(cls._fields_)[name]._length_ == wire.MAX_JOINTS


def test_service_names_and_constants_agree(pbd_ctrl):
    rust = rust_layout(pbd_ctrl)
    assert rust["services"] == {
        "state": ipc.STATE_SERVICE,
        "command": ipc.COMMAND_SERVICE,
        "state_event": ipc.STATE_EVENT,
        "command_event": ipc.COMMAND_EVENT,
    }
    c = rust["constants"]
    assert c["GRIPPER_OPEN"] == wire.GRIPPER_OPEN
    assert c["GRIPPER_CLOSED"] == wire.GRIPPER_CLOSED
    assert c["MODE_ZERO_TORQUE"] == wire.Mode.ZERO_TORQUE
    assert c["MODE_HOLD"] == wire.Mode.HOLD
    assert c["MODE_TEACH"] == wire.Mode.TEACH
    assert c["MODE_PLAY"] == wire.Mode.PLAY
    assert c["MODE_ECHO"] == wire.Mode.ECHO


def test_names_under_a_prefix():
    n = ipc.service_names("pbd/run-7/")
    assert n == {
        "state": "pbd/run-7/state",
        "command": "pbd/run-7/command",
        "state_event": "pbd/run-7/state_ready",
        "command_event": "pbd/run-7/command_ready",
    }


def test_the_home_posture_has_one_value_across_languages():
    """The plant's start posture is the controller's home and the learner's naive start."""
    import pbd
    from pbd_sim.plant import DEFAULT_Q0

    assert tuple(pbd.learn.HOME_Q) == tuple(DEFAULT_Q0)
