"""The public dual-arm descriptions of example-robot-data (installed with the bench
requirements) in ``pbd.dualarm`` against pinocchio, in the same run: every dual-arm robot of the
collection is loaded by both (fixed base), and for seeded random states the tool-frame poses,
world-aligned Jacobians, mass matrix and inverse dynamics are compared (joints matched by
name), plus the cooperative task space (eq. 1-5): our ``J_e`` = [J_a; J_r] against central
finite differences of eq. 1-5 applied to pinocchio's tool poses.

    .venv/bin/python bench/public_robots.py [--samples 5] [--seed 0]

A robot counts as OK when it loads and every figure agrees within 1e-8 (absolute, or relative
above 1; the finite differences within 1e-6). Ends with one line
``public_robots_ok=<k>/<n> max_err=<largest error over the robots that loaded>``.
The loader refuses three descriptions by design (a joint moving a body without mass: human's
virtual links, romeo's fingers, romeo_laas_small's gripper); they are listed with the reason.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys

import numpy as np
import pinocchio as pin

from pbd import dualarm, quat

#: robot -> (URDF under robots/, tool frame of arm 1, of arm 2)
ROBOTS = {
    "alex_nub_hands": ("alex_description/urdf/alex_nub_hands.urdf", "LeftGripperYawLink", "RightGripperYawLink"),
    "alex_psyonic_hands": ("alex_description/urdf/alex_psyonic_hands.urdf", "LeftGripperYawLink",
                           "RightGripperYawLink"),
    "alex_sake_hands": ("alex_description/urdf/alex_sake_hands.urdf", "LeftGripperYawLink", "RightGripperYawLink"),
    "baxter": ("baxter_description/urdf/baxter.urdf", "left_gripper", "right_gripper"),
    "centauro": ("centauro_description/urdf/centauro.urdf", "arm1_8", "arm2_8"),
    "g1_29dof": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", "left_rubber_hand", "right_rubber_hand"),
    "g1_29dof_with_hand": ("g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf", "left_hand_palm_link",
                           "right_hand_palm_link"),
    "human": ("human_description/robots/human.urdf", "left_hand", "right_hand"),
    "icub": ("icub_description/robots/icub.urdf", "l_gripper", "r_gripper"),
    "icub_reduced": ("icub_description/robots/icub_reduced.urdf", "l_gripper", "r_gripper"),
    "pr2": ("pr2_description/urdf/pr2.urdf", "l_gripper_tool_frame", "r_gripper_tool_frame"),
    "romeo": ("romeo_description/urdf/romeo.urdf", "l_gripper", "r_gripper"),
    "romeo_laas_small": ("romeo_description/urdf/romeo_laas_small.urdf", "l_gripper", "r_gripper"),
    "romeo_small": ("romeo_description/urdf/romeo_small.urdf", "l_gripper", "r_gripper"),
    "simple_humanoid": ("simple_humanoid_description/urdf/simple_humanoid.urdf", "l_wrist", "r_wrist"),
    "simple_humanoid_classical": ("simple_humanoid_description/urdf/simple_humanoid_classical.urdf", "l_wrist",
                                  "r_wrist"),
    "talos_full_v2": ("talos_data/robots/talos_full_v2.urdf", "gripper_left_base_link", "gripper_right_base_link"),
    "talos_full_v2_box": ("talos_data/robots/talos_full_v2_box.urdf", "gripper_left_base_link",
                          "gripper_right_base_link"),
    "talos_reduced": ("talos_data/robots/talos_reduced.urdf", "gripper_left_base_link", "gripper_right_base_link"),
    "talos_reduced_box": ("talos_data/robots/talos_reduced_box.urdf", "gripper_left_base_link",
                          "gripper_right_base_link"),
    "talos_reduced_corrected": ("talos_data/robots/talos_reduced_corrected.urdf", "gripper_left_base_link",
                                "gripper_right_base_link"),
    "tiago_dual": ("tiago_description/robots/tiago_dual.urdf", "arm_left_tool_link", "arm_right_tool_link"),
    "tiago_pro": ("tiago_pro_description/robots/tiago_pro.urdf", "arm_left_tool_link", "arm_right_tool_link"),
}
TOL, FD_TOL, FD_STEP = 1e-8, 1e-6, 1e-6


def robots_folder() -> pathlib.Path:
    for p in map(pathlib.Path, sys.path):
        f = p / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if f.is_dir():
            return f
    raise SystemExit("example-robot-data is not installed (pip install -r requirements-bench.txt)")


def scaled(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1.0))) if a.size else 0.0


class Pin:
    """Pinocchio's model of a URDF, driven by one coordinate per dof (a continuous joint's
    angle instead of pinocchio's cos/sin pair)."""

    def __init__(self, urdf: pathlib.Path, tools: tuple[str, str]):
        self.model = pin.buildModelFromUrdf(str(urdf))
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
        self.data = self.model.createData()
        self.frames = [self.model.getFrameId(t) for t in tools]
        self.names = [self.model.names[j] for j in range(1, self.model.njoints)]

    def q(self, per_dof: np.ndarray) -> np.ndarray:
        q = pin.neutral(self.model)
        for jid in range(1, self.model.njoints):
            j = self.model.joints[jid]
            x = per_dof[j.idx_v]
            if j.nq == 2:
                q[j.idx_q], q[j.idx_q + 1] = math.cos(x), math.sin(x)
            else:
                q[j.idx_q] = x
        return q

    def sample(self, rng) -> np.ndarray:
        m = self.model
        out = np.zeros(m.nv)
        for jid in range(1, m.njoints):
            j = m.joints[jid]
            lo, hi = (m.lowerPositionLimit[j.idx_q], m.upperPositionLimit[j.idx_q]) if j.nq == 1 else (0, 0)
            if not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
                lo, hi = -math.pi, math.pi
            out[j.idx_v] = rng.uniform(lo, hi)
        return out

    def tool_poses(self, per_dof: np.ndarray):
        pin.forwardKinematics(self.model, self.data, self.q(per_dof))
        pin.updateFramePlacements(self.model, self.data)
        out = []
        for f in self.frames:
            m = self.data.oMf[f]
            out.append((m.translation.copy(), quat.from_rotation_matrix(m.rotation)))
        return out


def coop(poses, hint=None):
    (p1, q1), (p2, q2) = poses
    pa, qa, pr, qr = dualarm.absolute_relative(p1, q1, p2, q2)
    return pa, qa, pr, qr


def compare(name: str, folder: pathlib.Path, samples: int, seed: int) -> dict:
    path, t1, t2 = ROBOTS[name]
    urdf = folder / path
    try:
        ours = dualarm.Model.from_urdf_file(str(urdf), t1, t2)
    except ValueError as e:
        return {"robot": name, "loaded": False, "reason": str(e)}
    ref = Pin(urdf, (t1, t2))
    ours_names = list(ours.joint_names)
    if sorted(ours_names) != sorted(ref.names):
        return {"robot": name, "loaded": True, "ok": False, "reason": "joint sets differ"}
    perm = np.array([ref.names.index(n) for n in ours_names])  # ours[k] = pinocchio's[perm[k]]
    tools = ours.tcp_frames
    rng = np.random.default_rng(seed)
    err = {"kinematics": 0.0, "jacobians": 0.0, "mass_matrix": 0.0, "rnea": 0.0, "cooperative_fd": 0.0}
    for _ in range(samples):
        x = ref.sample(rng)
        v, a = rng.uniform(-1, 1, ref.model.nv), rng.uniform(-1, 1, ref.model.nv)
        qp = ref.q(x)
        q, vo, ao = x[perm], v[perm], a[perm]
        ours.forward_kinematics(q)
        pin.forwardKinematics(ref.model, ref.data, qp)
        pin.updateFramePlacements(ref.model, ref.data)
        pin.computeJointJacobians(ref.model, ref.data, qp)
        for f, tool in zip(ref.frames, tools):
            p, qq = ours.frame_pose(tool)
            m = ref.data.oMf[f]
            err["kinematics"] = max(err["kinematics"], scaled(p, m.translation),
                                    scaled(quat.to_rotation_matrix(qq), m.rotation))
            jp = pin.getFrameJacobian(ref.model, ref.data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:, perm]
            err["jacobians"] = max(err["jacobians"], scaled(ours.compute_frame_jacobian(q, tool), jp))
        hp = pin.crba(ref.model, ref.data, qp).copy()
        hp = np.triu(hp) + np.triu(hp, 1).T
        err["mass_matrix"] = max(err["mass_matrix"], scaled(ours.crba(q), hp[np.ix_(perm, perm)]))
        err["rnea"] = max(err["rnea"], scaled(ours.rnea(q, vo, ao), pin.rnea(ref.model, ref.data, qp, v, a)[perm]))
        # eq. 1-5 on pinocchio's poses, differentiated numerically, against our J_e
        je = np.asarray(ours.cooperative_state(q, np.zeros_like(q))["j_e"])
        c0 = coop(ref.tool_poses(x))
        fd = np.zeros_like(je)
        for k in range(len(q)):
            hi, lo = x.copy(), x.copy()
            hi[perm[k]] += FD_STEP
            lo[perm[k]] -= FD_STEP
            ch, cl = coop(ref.tool_poses(hi)), coop(ref.tool_poses(lo))
            if np.dot(ch[3], c0[3]) < 0 or np.dot(cl[3], c0[3]) < 0:  # another branch of eq. 5
                continue
            d = 2 * FD_STEP
            fd[0:3, k] = (ch[0] - cl[0]) / d
            fd[3:6, k] = quat.rotation_error(ch[1], cl[1]) / d
            fd[6:9, k] = (ch[2] - cl[2]) / d
            fd[9:12, k] = quat.rotation_error(ch[3], cl[3]) / d
        err["cooperative_fd"] = max(err["cooperative_fd"], scaled(je, fd))
    ok = all(v <= TOL for k, v in err.items() if k != "cooperative_fd") and err["cooperative_fd"] <= FD_TOL
    return {"robot": name, "loaded": True, "ok": ok, "nv": ours.nv, "warnings": len(ours.warnings), **err}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    folder = robots_folder()
    rows = [compare(n, folder, a.samples, a.seed) for n in ROBOTS]
    for r in rows:
        if not r["loaded"]:
            print(f"{r['robot']:26s} refused: {r['reason']}")
        else:
            figs = " ".join(f"{k}={r[k]:.1e}" for k in ("kinematics", "jacobians", "mass_matrix", "rnea",
                                                        "cooperative_fd") if k in r)
            print(f"{r['robot']:26s} {'ok ' if r['ok'] else 'BAD'} nv={r.get('nv')} warnings={r.get('warnings')} {figs}")
    loaded = [r for r in rows if r["loaded"] and "kinematics" in r]
    worst = max((max(r[k] for k in ("kinematics", "jacobians", "mass_matrix", "rnea")) for r in loaded), default=float("nan"))
    print(f"public_robots_ok={sum(1 for r in rows if r.get('ok'))}/{len(rows)} max_err={worst:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
