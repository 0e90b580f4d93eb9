"""Run the MuJoCo plant in lockstep with a controller over iceoryx2.

    python -m pbd_sim --prefix pbd/run1 --duration 5 [--spin] [--viewer]
                      [--operator profile.json] [--no-grasp] [--timeout 2.0] [--json out.json]
                      [--teach-plan plan.json --truth-path path.json [--stop-when-done]]
                      [--fixture-stiffness 2000|20000|none] [--fixture-trace]
                      [--randomise SEED [--randomise-ranges ranges.json]] [--stop-after-release S]
                      [--record out/run.mp4 [--record-fps 30] [--record-size 640x480] [--record-camera NAME]]
                      [--urdf robot.urdf [--tool-frames LEFT RIGHT] [--ft-frames LEFT RIGHT]]
                      [--scene assembly|bare] [--q0 '[0.1, ...]']

Start the controller first or after (the plant waits ``--connect-timeout`` seconds for its
ports), e.g. ``target/release/pbd-ctrl echo-hold --prefix pbd/run1``. The operator profile is
JSON: ``{"segments": [{"t0": 0.5, "t1": 1.5, "arm": "left", "wrench": [10, 0, 0, 0, 0, 0],
"ramp": 0.1}]}`` (world-frame wrench at the wrist link, above the F/T sensor). With
``--viewer`` the MuJoCo viewer shows the run and its mouse perturbations (double-click a body,
Ctrl + right-drag to push) act on the robot together with the scripted operator.

With ``--teach-plan`` and ``--truth-path`` (both, instead of ``--operator``) a simulated teacher
(:class:`pbd_sim.operator.TeachingOperator`) pushes the wrists along and across the truth path
following the plan; ``--stop-when-done`` ends the run when the plan is finished. The calibration
fixture (a spring-loaded plate, :class:`pbd_sim.scene.FixtureParams`) has
``--fixture-stiffness`` N/m (default 2000; ``none``: no fixture).

``--record out/run.mp4`` renders the run offscreen into an MP4 (:mod:`pbd_sim.video`: MuJoCo's
renderer, EGL where there is no display; a frame each ``1 / --record-fps`` simulated seconds, from
the default front view or a camera of the model). ``--viewer`` needs a display and says so.

``--randomise SEED`` runs the scene :func:`pbd_sim.randomise.sample` draws for the seed (grasp
offsets, pedestal position, friction, clearance; ``docs/randomisation.md``), within the default
ranges or those of ``--randomise-ranges`` (JSON, the keys of :class:`pbd_sim.randomise.Ranges`).
The controller is not told. ``--stop-after-release S`` ends the run S seconds after both
hands have let go of their parts (a trial; ``released_at`` in the summary).

``--urdf`` runs another dual-arm robot (default ``models/bimanual_lwr4.urdf``): the wire carries
its revolute/continuous/prismatic joints in document order (:func:`pbd_sim.wire.urdf_joint_names`),
``--tool-frames`` and ``--ft-frames`` name its TCP and wrist F/T sensor links (default
``left_tcp right_tcp`` and ``left_ft_sensor right_ft_sensor``), ``--q0`` (a JSON list in that
order) its start posture (default: the LWR's home, or the midpoints of the joint limits for
another robot). ``--scene bare`` runs the robot alone on a floor: no table, parts or fixture;
gripper commands are ignored, and the part ground truth (``insertion``, ``seat``, ``latched``,
``peak_force``, ``peak_force_time``, ``latched_at``) is ``null`` in the summary.

Prints one JSON line: lockstep statistics (ticks/s, round-trip p50/p99) and the ground truth
(insertion, seat, peak contact forces, limit violations), the randomised scene (``scene``: the
seed and the drawn values, ``null`` without ``--randomise``) and ``peak_force``: the peak contact
force between tube A and tube B until the latch snaps (``relative_insertion``; with the snap and
after it: ``relative_with_latch``) and between the joined tube (A or B) and the pedestal with its
peg up to the release (``absolute_insertion``; ``absolute_with_release`` also counts the tube
settling after the hands let go), in N; ``peak_force_time`` when each peak happened and
``latched_at`` when the latch snapped (simulation time, s; ``null``: never).
"""

from __future__ import annotations

import argparse
import json
import sys

from . import video

# MuJoCo picks its GL backend when it is imported (by the modules below): headless, a recording
# renders with EGL
if "--record" in sys.argv:
    video.use_egl_without_display()

import numpy as np  # noqa: E402

from .ground_truth import ContactMonitor  # noqa: E402
from .ipc import PlantEndpoint, run_lockstep  # noqa: E402
from .operator import TeachingOperator  # noqa: E402
from .plant import DEFAULT_URDF, SCENES, OperatorProfile, Plant, PlantConfig, SequenceError  # noqa: E402
from .randomise import Ranges, sample  # noqa: E402
from .scene import FIXTURE_STIFFNESS_SOFT, PEDESTAL, TUBE_A, TUBE_B  # noqa: E402
from .wire import urdf_joint_names  # noqa: E402


class ReleaseStop:
    """Ends the run ``after`` seconds once both hands have let go of their parts (a trial: the
    skill's release, then time for the joined tube to settle on the pedestal)."""

    def __init__(self, after: float):
        self.after = after
        self.released_at: float | None = None

    def __call__(self, plant: Plant, _cmd) -> None:
        if self.released_at is None:
            if not (plant.holding("left") or plant.holding("right")):
                self.released_at = plant.time
        elif plant.time - self.released_at >= self.after:
            raise OperatorDone()


class OperatorDone(Exception):
    """The teaching operator finished its plan (``--stop-when-done``)."""


def _stiffness(text: str) -> float | None:
    if text.strip().lower() in ("none", "off", "no"):
        return None
    v = float(text)
    if not (v > 0.0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"fixture stiffness must be positive and finite (or none), got {text}")
    return v


class FixtureTrace:
    """Ground truth of the calibration fixture every ``every`` ticks: time, plate displacement
    [m], tube-plate contact force [N], both TCP positions [m] (for the effective stiffness the
    controller's estimator should find)."""

    def __init__(self, every: int = 10):
        self.every = every
        self.k = 0
        self.rows: dict[str, list] = {"t": [], "displacement": [], "contact_force": [], "tcp_left": [], "tcp_right": []}

    def __call__(self, plant: Plant, _cmd) -> None:
        self.k += 1
        if self.k % self.every:
            return
        fx = plant.fixture()
        d = plant.data
        self.rows["t"].append(round(plant.time, 6))
        self.rows["displacement"].append(fx.displacement)
        self.rows["contact_force"].append(fx.contact_force)
        self.rows["tcp_left"].append(d.xpos[plant.tcp_body["left"]].tolist())
        self.rows["tcp_right"].append(d.xpos[plant.tcp_body["right"]].tolist())


class ViewerHook:
    """Syncs the passive viewer every ``every`` ticks; the mouse perturbation it writes into
    ``xfrc_applied`` is kept as the base on which the plant adds the operator wrenches."""

    def __init__(self, plant: Plant, every: int = 33):
        import mujoco.viewer

        self.plant = plant
        self.every = every
        self.viewer = mujoco.viewer.launch_passive(plant.model, plant.data)
        self.k = 0

    def __call__(self, plant: Plant, _cmd) -> None:
        self.k += 1
        if self.k % self.every:
            return
        d = plant.data
        d.xfrc_applied[:] = 0.0
        self.viewer.sync()  # applies the mouse perturbation to xfrc_applied
        plant.xfrc_base[:] = d.xfrc_applied
        if not self.viewer.is_running():
            raise KeyboardInterrupt


def peak_forces(contacts: ContactMonitor, at_latch: dict | None = None,
                at_release: dict | None = None) -> dict[str, float]:
    """Peak contact force [N] of each insertion: tube B in tube A (relative, up to the moment
    the latch snaps: ``at_latch``, the monitor's peaks then; the snap itself pulls B home with
    the weld's stiffness within a few ticks, whatever the controller does, and is reported as
    ``relative_with_latch``) and the joined tube (A or B) on the pedestal body, its block and peg
    (absolute, up to the moment both hands have let go: ``at_release``; the tube settling on the
    pedestal after that is reported as ``absolute_with_release``)."""
    def pedestal(peaks: dict) -> float:
        return max(peaks.get(tuple(sorted((PEDESTAL, t))), 0.0) for t in (TUBE_A, TUBE_B))

    peak = contacts.peak_between
    before = at_latch.get(tuple(sorted((TUBE_A, TUBE_B))), 0.0) if at_latch is not None else peak(TUBE_A, TUBE_B)
    placed = pedestal(at_release if at_release is not None else contacts.peak)
    return {"relative_insertion": round(before, 2), "relative_with_latch": round(peak(TUBE_A, TUBE_B), 2),
            "absolute_insertion": round(placed, 2), "absolute_with_release": round(pedestal(contacts.peak), 2)}


def peak_force_times(contacts: ContactMonitor, at_latch: dict | None = None, at_release: dict | None = None,
                     peaks_at_release: dict | None = None) -> dict[str, float | None]:
    """The simulation time [s] of each of :func:`peak_forces`' peaks (``at_latch``,
    ``at_release``: the monitor's peak times when the latch snapped and when the hands let go,
    ``peaks_at_release`` its peaks then; ``None``: no such contact)."""
    rel = tuple(sorted((TUBE_A, TUBE_B)))

    def on_pedestal(peaks: dict) -> tuple:
        return max((tuple(sorted((PEDESTAL, t))) for t in (TUBE_A, TUBE_B)), key=lambda k: peaks.get(k, 0.0))

    times = contacts.peak_time
    placed = times.get(on_pedestal(contacts.peak)) if at_release is None else \
        at_release.get(on_pedestal(peaks_at_release or {}))
    return {"relative_insertion": (at_latch if at_latch is not None else times).get(rel),
            "relative_with_latch": times.get(rel), "absolute_insertion": placed,
            "absolute_with_release": times.get(on_pedestal(contacts.peak))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pbd_sim", description=__doc__.split("\n\n")[0])
    ap.add_argument("--prefix", default="pbd", help="iceoryx2 service prefix")
    ap.add_argument("--duration", type=float, default=5.0, help="simulated seconds")
    ap.add_argument("--timestep", type=float, default=None,
                    help="simulation step = the controller's period [s], 1e-4..2e-3 (default 5e-4, what the "
                         "contact parameters are tuned for); pbd-ctrl passes its loop.period_us")
    ap.add_argument("--spin", action="store_true", help="busy-poll for commands (lowest latency)")
    ap.add_argument("--viewer", action="store_true", help="open the MuJoCo viewer")
    ap.add_argument("--operator", help="operator profile JSON file")
    ap.add_argument("--no-grasp", action="store_true", help="start with the parts on the table")
    ap.add_argument("--timeout", type=float, default=2.0, help="controller silence that aborts [s]")
    ap.add_argument("--connect-timeout", type=float, default=30.0)
    ap.add_argument("--json", help="also write the summary to this file")
    ap.add_argument("--teach-plan", help="teaching operator plan JSON (needs --truth-path)")
    ap.add_argument("--truth-path", help="truth path JSON of the teaching operator (needs --teach-plan)")
    ap.add_argument("--stop-when-done", action="store_true", help="end the run when the teaching plan is done")
    ap.add_argument("--fixture-trace", action="store_true",
                    help="record the fixture's ground truth every 5 ms into the summary (fixture_trace)")
    ap.add_argument("--fixture-stiffness", type=_stiffness, default=FIXTURE_STIFFNESS_SOFT,
                    help="calibration fixture spring [N/m] (2000 soft, 20000 stiff) or none")
    ap.add_argument("--stop-after-release", type=float, metavar="S",
                    help="end the run S seconds after both hands have released their parts")
    ap.add_argument("--randomise", type=int, metavar="SEED", help="randomise the scene with this seed")
    ap.add_argument("--randomise-ranges", metavar="FILE", help="ranges of the randomisation, JSON (needs --randomise)")
    ap.add_argument("--record", metavar="MP4", help="render the run offscreen into this MP4 file")
    ap.add_argument("--record-fps", type=float, default=30.0, help=f"frames per simulated second (1..{video.MAX_FPS:g})")
    ap.add_argument("--record-size", default="640x480", help="WIDTHxHEIGHT, even numbers (default 640x480)")
    ap.add_argument("--record-camera", metavar="NAME", help="a camera of the model (default: the front view)")
    ap.add_argument("--urdf", default=DEFAULT_URDF, metavar="PATH", help="the robot (default: the LWR assembly robot)")
    ap.add_argument("--tool-frames", nargs=2, metavar=("LEFT", "RIGHT"), default=("left_tcp", "right_tcp"),
                    help="TCP links of the robot's arms (default: left_tcp right_tcp)")
    ap.add_argument("--ft-frames", nargs=2, metavar=("LEFT", "RIGHT"), default=("left_ft_sensor", "right_ft_sensor"),
                    help="wrist F/T sensor links (default: left_ft_sensor right_ft_sensor)")
    ap.add_argument("--scene", choices=SCENES, default="assembly",
                    help="assembly: table, pedestal, tubes, fixture; bare: the robot alone on a floor")
    ap.add_argument("--q0", metavar="JSON", help="start posture, a JSON list in wire order (URDF joint order)")
    a = ap.parse_args(argv)
    if a.viewer and not video.has_display():
        ap.error("--viewer needs a display (DISPLAY is not set); --record out/run.mp4 renders offscreen")
    if (a.record_camera or a.record_fps != 30.0 or a.record_size != "640x480") and not a.record:
        ap.error("--record-fps, --record-size and --record-camera need --record")
    record_size = None
    if a.record:
        try:
            record_size = video.parse_size(a.record_size)
        except ValueError as e:
            ap.error(str(e))
    if (a.teach_plan is None) != (a.truth_path is None):
        ap.error("--teach-plan and --truth-path go together")
    if a.teach_plan and a.operator:
        ap.error("--operator and --teach-plan exclude each other")
    if a.stop_when_done and not a.teach_plan:
        ap.error("--stop-when-done needs --teach-plan")
    if a.stop_after_release is not None and not (0.0 <= a.stop_after_release <= 60.0):
        ap.error("--stop-after-release must be in [0, 60] s")
    if a.randomise_ranges and a.randomise is None:
        ap.error("--randomise-ranges needs --randomise")
    try:
        names = urdf_joint_names(a.urdf)
    except ValueError as e:
        ap.error(f"--urdf: {e}")
    for opt, frames in (("--tool-frames", a.tool_frames), ("--ft-frames", a.ft_frames)):
        if len(set(frames)) != 2 or not all(f.strip() for f in frames):
            ap.error(f"{opt} {' '.join(frames)}: two different link names")
    q0 = None
    if a.q0 is not None:
        try:
            q0 = json.loads(a.q0)
        except json.JSONDecodeError as e:
            ap.error(f"--q0: not JSON ({e})")
        if (not isinstance(q0, list) or len(q0) != len(names)
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in q0)):
            ap.error(f"--q0: must be a list of {len(names)} finite numbers (the joints of {a.urdf}), got {a.q0}")
    bare = a.scene == "bare"
    if bare:
        for opt, given in (("--teach-plan", a.teach_plan), ("--randomise", a.randomise is not None),
                           ("--stop-after-release", a.stop_after_release is not None),
                           ("--fixture-trace", a.fixture_trace)):
            if given:
                ap.error(f"{opt} needs the parts: --scene assembly")
    draw = None
    if a.randomise is not None:
        try:
            ranges = Ranges()
            if a.randomise_ranges:
                with open(a.randomise_ranges) as f:
                    ranges = Ranges.from_json(f.read())
            draw = sample(a.randomise, ranges)
        except (OSError, ValueError) as e:
            ap.error(f"--randomise: {e}")

    operator = None
    teacher = None
    if a.operator:
        with open(a.operator) as f:
            operator = OperatorProfile.from_json(json.load(f))
    if a.teach_plan:
        try:
            teacher = operator = TeachingOperator.from_files(a.truth_path, a.teach_plan)
        except ValueError as e:
            ap.error(str(e))
    cfg = PlantConfig(urdf=a.urdf, scene_kind=a.scene, tool_frames=tuple(a.tool_frames), ft_frames=tuple(a.ft_frames),
                      q0=q0, grasped=(False, False) if a.no_grasp else (True, True),
                      fixture_stiffness=a.fixture_stiffness)
    if draw is not None:
        cfg = draw.apply(cfg)
    try:
        plant = Plant(cfg, operator=operator)
    except ValueError as e:
        ap.error(f"--urdf {a.urdf} (--tool-frames {' '.join(a.tool_frames)}, --ft-frames "
                 f"{' '.join(a.ft_frames)}): {e}")
    if a.timestep is not None:
        if not 1e-4 <= a.timestep <= 2e-3:
            ap.error(f"--timestep {a.timestep}: must be in [1e-4, 2e-3] s")
        if abs(a.timestep - plant.model.opt.timestep) > 1e-12:
            print(f"pbd_sim: warning: timestep {a.timestep * 1e3:g} ms (contacts are tuned for "
                  f"{plant.model.opt.timestep * 1e3:g} ms)", file=sys.stderr)
        plant.model.opt.timestep = a.timestep
    ep = PlantEndpoint(a.prefix, spin=a.spin)
    hooks = [ViewerHook(plant)] if a.viewer else []
    recorder = None
    if a.record:
        try:
            recorder = video.VideoRecorder(plant, a.record, a.record_fps, record_size, a.record_camera)
        except (ValueError, RuntimeError, OSError) as e:
            ap.error(f"--record: {e}")
        hooks.append(recorder)
    trace = FixtureTrace() if a.fixture_trace and plant.fixture() is not None else None
    if trace is not None:
        hooks.append(trace)
    release = None
    if a.stop_after_release is not None:
        release = ReleaseStop(a.stop_after_release)
        hooks.append(release)
    if a.stop_when_done:
        def stop_when_done(plant, cmd):
            if teacher.done:
                raise OperatorDone()
        hooks.append(stop_when_done)

    def hook(plant, cmd):
        for h in hooks:
            h(plant, cmd)
    ticks = int(round(a.duration / plant.model.opt.timestep))
    error = None
    stats = None
    try:
        ep.wait_for_controller(a.connect_timeout)
        stats = run_lockstep(plant, ep, ticks, timeout=a.timeout, on_tick=hook if hooks else None)
    except OperatorDone:
        pass
    except (SequenceError, TimeoutError, KeyboardInterrupt) as e:
        error = f"{type(e).__name__}: {e}"
    finally:
        ep.close()
        if recorder is not None:
            recorder.close()
    ins = plant.insertion()
    seat = plant.seat()
    summary = {
        "lockstep": stats.summary() if stats else None,
        "error": error,
        "ticks_done": plant.seq,
        "sim_time": round(plant.time, 6),
        "insertion": None if ins is None else {
            "depth_ratio": round(ins.depth_ratio, 4), "misalignment_deg": round(ins.misalignment_deg, 3),
            "success": ins.success},
        "latched": plant.latched if plant.has_parts else None,
        "released_at": None if release is None else release.released_at,
        "seat": None if seat is None else {
            "height_error": round(seat.height_error, 5), "lateral_error": round(seat.lateral_error, 5),
            "success": seat.success},
        "peak_contact_force": {"/".join(k): round(v, 2) for k, v in plant.contacts.peak.items()},
        "limits": {"joint_violations": plant.limits.joint_violations,
                   "torque_violations": plant.limits.torque_violations,
                   "velocity_violations": plant.limits.velocity_violations,
                   "max_velocity_ratio": round(plant.limits.max_velocity_ratio, 4),
                   "max_torque_ratio": round(plant.limits.max_torque_ratio, 4)},
        "final_q": np.round(plant.q(), 5).tolist(),
        "scene": None if draw is None else draw.as_dict(),
        "peak_force": peak_forces(plant.contacts, plant.peak_at_latch, plant.peak_at_release)
        if plant.has_parts else None,
        "peak_force_time": peak_force_times(plant.contacts, plant.peak_time_at_latch, plant.peak_time_at_release,
                                            plant.peak_at_release) if plant.has_parts else None,
        "latched_at": plant.latched_at,
    }
    fx = plant.fixture()
    summary["fixture"] = None if fx is None else fx.as_dict()
    if recorder is not None:
        summary["video"] = {"path": a.record, "frames": recorder.frames, "fps": a.record_fps}
    if trace is not None:
        summary["fixture_trace"] = trace.rows
    if teacher is not None:
        summary["operator"] = teacher.summary()
    line = json.dumps(summary)
    print(line)
    if a.json:
        with open(a.json, "w") as f:
            f.write(line + "\n")
    return 0 if error is None else 1


if __name__ == "__main__":
    sys.exit(main())
