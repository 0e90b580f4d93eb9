"""Lockstep round trip between the Python plant and a minimal Rust controller peer
(`pbd-ctrl echo-hold`) over iceoryx2: sequence numbers, latency, the plant's seq check, spin
mode, and cleanup of a dead controller's resources."""

import json
import signal
import subprocess

import numpy as np
import pytest

from pbd_sim.ipc import ControllerTimeout, PlantEndpoint, run_lockstep
from pbd_sim.plant import Plant, PlantConfig, SequenceError
from pbd_sim.wire import Mode


def start_echo(pbd_ctrl, prefix, *extra):
    return subprocess.Popen(
        [pbd_ctrl, "echo-hold", "--prefix", prefix, "--idle-timeout-ms", "2000", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def finish(proc):
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def plant():
    return Plant(PlantConfig(grasped=(False, False)))


def test_round_trip_sequence_numbers_and_latency(pbd_ctrl, prefix, plant):
    plant.reset()
    n = 2000  # 1 s of simulated time
    proc = start_echo(pbd_ctrl, prefix, "--ticks", str(n))
    ep = PlantEndpoint(prefix)
    try:
        ep.wait_for_controller(10.0)
        seqs = []
        modes = set()

        def on_tick(p, cmd):
            seqs.append(cmd.seq)
            modes.add(cmd.mode)

        stats = run_lockstep(plant, ep, n, timeout=2.0, on_tick=on_tick)
    finally:
        ep.close()
    peer = finish(proc)
    assert seqs == list(range(n))
    assert modes == {Mode.ECHO}
    assert peer["ticks"] == n and peer["first_seq"] == 0 and peer["last_seq"] == n - 1
    assert peer["seq_gaps"] == 0 and peer["wait"] == "event"
    assert plant.seq == n and plant.time == pytest.approx(n * 0.0005)
    # the PD of the peer acted: the arms stay near the start (they would fall with zero torque)
    assert np.abs(plant.q() - plant.q0).max() < 0.3
    s = stats.summary()
    print("\nlockstep event mode:", s, "peer:", peer)
    assert s["rtt_p50_us"] > 0 and np.isfinite(s["rtt_p99_us"])


def test_lockstep_is_deterministic(pbd_ctrl, prefix, plant):
    finals = []
    for run in range(2):
        plant.reset()
        pre = f"{prefix}-{run}"
        proc = start_echo(pbd_ctrl, pre, "--ticks", "600")
        ep = PlantEndpoint(pre)
        try:
            ep.wait_for_controller(10.0)
            run_lockstep(plant, ep, 600, timeout=2.0)
        finally:
            ep.close()
        finish(proc)
        finals.append(np.concatenate([plant.data.qpos, plant.data.qvel]).copy())
    assert np.array_equal(finals[0], finals[1])  # bit-identical


def test_wrong_sequence_number_from_the_controller_is_detected(pbd_ctrl, prefix, plant):
    plant.reset()
    proc = start_echo(pbd_ctrl, prefix, "--corrupt-seq-at", "50", "--idle-timeout-ms", "300")
    ep = PlantEndpoint(prefix)
    try:
        ep.wait_for_controller(10.0)
        with pytest.raises(SequenceError) as e:
            run_lockstep(plant, ep, 200, timeout=2.0)
    finally:
        ep.close()
    assert e.value.expected == 50 and e.value.got == 57
    assert plant.seq == 50  # tick 50 was not stepped
    peer = finish(proc)
    assert peer["ended_by"] == "idle-timeout" and peer["ticks"] == 51


def test_spin_mode_round_trip(pbd_ctrl, prefix, plant):
    plant.reset()
    n = 300
    proc = start_echo(pbd_ctrl, prefix, "--ticks", str(n), "--spin")
    ep = PlantEndpoint(prefix)
    try:
        ep.wait_for_controller(10.0)
        stats = run_lockstep(plant, ep, n, timeout=2.0)
    finally:
        ep.close()
    peer = finish(proc)
    assert peer["wait"] == "spin" and peer["ticks"] == n and peer["seq_gaps"] == 0
    print("\nlockstep spin mode (controller spins):", stats.summary())


def test_silent_controller_times_out(prefix):
    ep = PlantEndpoint(prefix)
    try:
        with pytest.raises(ControllerTimeout):
            ep.wait_for_controller(0.05)
    finally:
        ep.close()


def test_dead_controller_resources_are_cleaned_up(pbd_ctrl, prefix, plant):
    dead = start_echo(pbd_ctrl, prefix, "--startup-timeout-ms", "20000")
    # a probe endpoint that exists before the crash (so its creation cleans up nothing)
    probe = PlantEndpoint(prefix, node_name="pbd-probe")
    try:
        probe.wait_for_controller(10.0)
        dead.send_signal(signal.SIGKILL)
        dead.wait(timeout=5)
        # the killed controller's ports are still registered: stale resources
        assert probe.controller_present()
        # a plant starting now cleans the dead node up (iceoryx2 cleans dead nodes on node
        # creation, PlantEndpoint also calls try_cleanup_dead_nodes): no phantom controller
        ep = PlantEndpoint(prefix)
        try:
            assert not ep.controller_present()
            assert not probe.controller_present()
            # and a fresh controller on the same prefix works
            plant.reset()
            proc = start_echo(pbd_ctrl, prefix, "--ticks", "100")
            ep.wait_for_controller(10.0)
            run_lockstep(plant, ep, 100, timeout=2.0)
        finally:
            ep.close()
    finally:
        probe.close()
    assert finish(proc)["ticks"] == 100


@pytest.mark.parametrize("mode", ["event", "spin"])
def test_controller_peer_shuts_down_cleanly_on_sigint(pbd_ctrl, prefix, mode):
    extra = ["--spin"] if mode == "spin" else []
    proc = start_echo(pbd_ctrl, prefix, "--startup-timeout-ms", "20000", *extra)
    probe = PlantEndpoint(prefix, node_name="pbd-probe")
    try:
        probe.wait_for_controller(10.0)
        proc.send_signal(signal.SIGINT)
        peer = finish(proc)  # exit code 0 and a summary, well before the startup timeout
    finally:
        probe.close()
    assert peer["ended_by"] == "signal" and peer["ticks"] == 0 and peer["wait"] == mode
