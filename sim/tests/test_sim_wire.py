"""The ctypes mirror agrees with the Rust wire contract (`pbd-ctrl wire-layout`)."""

import ctypes
import json
import subprocess

from pbd_sim import ipc, wire


def rust_layout(pbd_ctrl):
    out = subprocess.run([pbd_ctrl, "wire-layout"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def test_struct_sizes_offsets_and_type_names_agree(pbd_ctrl):
    rust = rust_layout(pbd_ctrl)
    py = wire.layout_dict()
    assert rust["layout_version"] == py["layout_version"] == wire.LAYOUT_VERSION
    assert rust["n_joints"] == wire.N_JOINTS == len(wire.JOINT_NAMES)
    assert rust["joint_names"] == wire.JOINT_NAMES  # names and order, not only the count
    for key in ("state", "command"):
        assert rust[key]["type_name"] == py[key]["type_name"]
        assert rust[key]["size"] == py[key]["size"], key
        assert rust[key]["align"] == py[key]["align"], key
        assert rust[key]["fields"] == py[key]["fields"], key
    assert ctypes.sizeof(wire.PlantState) == 496
    assert ctypes.sizeof(wire.PlantCommand) == 160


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
