"""Pinocchio's answers for the vendored public dual-arm descriptions (the oracle of
``crates/dualarm/tests/golden_pinocchio.rs``). Needs the bench requirements (``pin``):

    .venv/bin/python -m pip install -r requirements-bench.txt
    .venv/bin/python tests/public_robots/make_golden.py

Each robot is loaded fixed-base with ``pin.buildModelFromUrdf`` (no root joint, mimic joints as
ordinary joints, gravity (0, 0, -9.81)). Per robot, ``SAMPLES`` seeded states: q uniform within
the joint limits (continuous or unlimited joints within [-pi, pi]; pinocchio's cos/sin pair of a
continuous joint is written as its angle), v and a uniform in [-1, 1]. Written: the joint names
in pinocchio's order (depth first, children in alphabetical order of joint name: match by
name), the tool frames' world poses, their Jacobians (LOCAL_WORLD_ALIGNED, rows [linear;
angular]), the mass matrix (crba, symmetrised) and the inverse dynamics (rnea).
"""

import json
import math
import pathlib

import numpy as np
import pinocchio as pin

HERE = pathlib.Path(__file__).resolve().parent
#: robot -> (tool frame of arm 1, of arm 2)
ROBOTS = {
    "baxter": ("left_gripper", "right_gripper"),
    "centauro": ("arm1_8", "arm2_8"),
    "g1_29dof": ("left_rubber_hand", "right_rubber_hand"),
    "pr2": ("l_gripper_tool_frame", "r_gripper_tool_frame"),
    "simple_humanoid": ("l_wrist", "r_wrist"),
    "tiago_pro": ("arm_left_tool_link", "arm_right_tool_link"),
}
SAMPLES = 2


def state(model, rng):
    """q (pinocchio's, size nq) and the same as one angle or position per dof (size nv)."""
    q = pin.neutral(model)
    per_dof = np.zeros(model.nv)
    for jid in range(1, model.njoints):
        j = model.joints[jid]
        iq, iv = j.idx_q, j.idx_v
        if j.nq == 2 and j.nv == 1:  # continuous: (cos, sin)
            th = rng.uniform(-math.pi, math.pi)
            q[iq], q[iq + 1] = math.cos(th), math.sin(th)
            per_dof[iv] = th
        elif j.nq == 1 and j.nv == 1:
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            if not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
                lo, hi = -math.pi, math.pi
            q[iq] = per_dof[iv] = rng.uniform(lo, hi)
        else:
            raise ValueError(f"joint {model.names[jid]}: nq={j.nq} nv={j.nv} unsupported")
    return q, per_dof


def golden(name: str, tools: tuple[str, str], seed: int = 0) -> dict:
    model = pin.buildModelFromUrdf(str(HERE / f"{name}.urdf"))
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    data = model.createData()
    frames = [model.getFrameId(t) for t in tools]
    rng = np.random.default_rng(seed)
    samples = []
    for _ in range(SAMPLES):
        q, q_dof = state(model, rng)
        v, a = rng.uniform(-1.0, 1.0, model.nv), rng.uniform(-1.0, 1.0, model.nv)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        tool = []
        for f in frames:
            m = data.oMf[f]
            jac = pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            tool.append({"p": m.translation.tolist(), "R": m.rotation.tolist(), "J": jac.tolist()})
        h = pin.crba(model, data, q).copy()
        h = np.triu(h) + np.triu(h, 1).T
        samples.append({"q": q_dof.tolist(), "v": v.tolist(), "a": a.tolist(), "tools": tool,
                        "H": h.tolist(), "rnea": pin.rnea(model, data, q, v, a).tolist()})
    return {"robot": name, "pinocchio": pin.__version__, "tools": list(tools),
            "joint_names": [model.names[j] for j in range(1, model.njoints)], "samples": samples}


def main() -> None:
    for name, tools in ROBOTS.items():
        out = HERE / f"{name}_pinocchio.json"
        out.write_text(json.dumps(golden(name, tools), allow_nan=False))
        print(f"{out.name}: {out.stat().st_size // 1024} KiB")


if __name__ == "__main__":
    main()
