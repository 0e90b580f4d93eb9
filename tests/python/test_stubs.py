"""The wheel's type stubs (``crates/py/python/pbd/*.pyi``, PEP 561 ``py.typed``) against the
installed wheel: ``mypy.stubtest`` finds every public name, signature, default and class kind
of the runtime in the stubs and nothing the runtime lacks; ``mypy --strict`` accepts typed user
code and rejects calls the stubs rule out."""

import subprocess
import sys
import textwrap

GOOD = """
import numpy as np
from pbd import dmp, dualarm, learn, quat

q: np.ndarray = quat.mul([1, 0, 0, 0], np.array([1.0, 0, 0, 0]))
axis, angle = quat.to_axis_angle(q)
model = dualarm.Model.from_urdf_str(dualarm.DEFAULT_URDF)
h = model.crba(np.zeros(model.nv)) @ np.ones(model.nv)
(p1, q1), (p2, q2) = model.tcp_poses(np.zeros(model.nv))
p_a, q_a, p_r, q_r = dualarm.absolute_relative(p1, q1, p2, q2)
nu: float = float(dmp.PhaseSignal.constant(1.0).eval(0.5)[0])
k = learn.StiffnessEstimator(alpha_s=0.9).update([0, 0, 0], [1, 0, 0])
n: int = len(learn.generate(3, 2).demos)
"""

BAD = {
    "a quaternion is not an angle": "from pbd import quat\nquat.slerp([1, 0, 0, 0], [1, 0, 0, 0], 'half')\n",
    "nv is an int": "from pbd import dualarm\nname: str = dualarm.Model.from_urdf_str(dualarm.DEFAULT_URDF).nv\n",
    "no such keyword": "from pbd import dmp\ndmp.PhaseSignal.constant(1.0, basis=3)\n",
}


def mypy(*args: str):
    return subprocess.run([sys.executable, "-m", "mypy", *args], capture_output=True, text=True)


def test_stubs_match_the_installed_wheel():
    r = subprocess.run([sys.executable, "-m", "mypy.stubtest", "pbd"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]


def test_typed_user_code_checks(tmp_path):
    f = tmp_path / "good.py"
    f.write_text(textwrap.dedent(GOOD))
    r = mypy("--strict", "--no-incremental", str(f))
    assert r.returncode == 0, r.stdout


def test_calls_the_stubs_rule_out_are_rejected(tmp_path):
    for what, code in BAD.items():
        f = tmp_path / "bad.py"
        f.write_text(code)
        r = mypy("--strict", "--no-incremental", str(f))
        assert r.returncode == 1 and "error" in r.stdout, f"{what}: {r.stdout}"
