"""The dual-arm robot model (pbd-dualarm): kinematics and dynamics from a URDF, the cooperative
task space (eq. 1-5, 26-27), the force map (eq. 21-24) and the control law (eq. 28-34).
Vectors of joint quantities are `(nv,)` in the model's dof order; poses are `(p (3,) [m],
q (4,) (w, x, y, z))` in the robot base frame; twists and wrenches are `[linear; angular]`."""

from typing import Any, final


import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Model", "DEFAULT_URDF", "absolute_relative", "arms_from_absolute_relative", "force_map", "force_map_inverse", "task_velocity", "adapt_stiffness", "adapted_stiffness_matrix", "damped_pseudo_inverse", "null_space_projector"]

_Array = NDArray[np.float64]
_Pose = tuple[_Array, _Array]
_CoopPose = tuple[_Array, _Array, _Array, _Array]

#: the project's robot (two 7-dof arms on a torso), URDF text
DEFAULT_URDF: str

@final
class Model:
    """The robot model and its workspace."""

    @staticmethod
    def from_urdf_file(path: str, tcp1: str = "left_tcp", tcp2: str = "right_tcp", armature: float = 0.0,
                       strict: bool = False) -> Model:
        """Loads a URDF file; the arms end at the frames `tcp1` (arm 1) and `tcp2` (arm 2);
        `armature` [kg m^2] is added to every joint's inertia; `strict` refuses physically
        inconsistent inertias instead of warning."""
    @staticmethod
    def from_urdf_str(text: str, tcp1: str = "left_tcp", tcp2: str = "right_tcp", armature: float = 0.0,
                      strict: bool = False) -> Model:
        """Loads a URDF from text (as `from_urdf_file`)."""
    def __copy__(self) -> Model:
        """A copy of the model with a fresh workspace."""
    def __deepcopy__(self, memo: dict[int, Any], /) -> Model: ...
    def __reduce__(self) -> tuple[Any, tuple[str, str, str, float, bool]]:
        """Pickled as the URDF text and load options it was made from."""
    @property
    def name(self) -> str: ...
    @property
    def nv(self) -> int:
        """Number of dofs."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def frame_names(self) -> list[str]: ...
    @property
    def tcp_frames(self) -> tuple[int, int]:
        """Frame indices of the two TCPs."""
    @property
    def arm_dofs(self) -> tuple[list[int], list[int]]:
        """Dof indices on each arm's chain (shared ones, e.g. the torso, in both)."""
    @property
    def shared_dofs(self) -> list[int]: ...
    @property
    def lower_limits(self) -> _Array:
        """(nv,) [rad or m]."""
    @property
    def upper_limits(self) -> _Array:
        """(nv,) [rad or m]."""
    @property
    def velocity_limits(self) -> _Array:
        """(nv,) [rad/s or m/s]."""
    @property
    def effort_limits(self) -> _Array:
        """(nv,) [N m or N]."""
    @property
    def gravity(self) -> _Array:
        """(3,) [m/s^2]."""
    @property
    def warnings(self) -> list[str]:
        """What the description got away with, one message per body."""
    def frame_index(self, name: str) -> int: ...
    def joint_index(self, name: str) -> int: ...
    def forward_kinematics(self, q: ArrayLike) -> None:
        """Forward kinematics of every frame for `q` (results stay in the model's data)."""
    def frame_pose(self, frame: int) -> _Pose:
        """World pose of a frame after `forward_kinematics`."""
    def tcp_poses(self, q: ArrayLike) -> tuple[_Pose, _Pose]:
        """Both TCP poses for `q`: `((p1, q1), (p2, q2))`."""
    def compute_frame_jacobian(self, q: ArrayLike, frame: int) -> _Array:
        """Geometric Jacobian (6, nv) of a frame, world-aligned."""
    def frame_jdot_qdot(self, q: ArrayLike, qd: ArrayLike, frame: int) -> _Array:
        """`Jdot qdot` (6,) of a frame (world-aligned)."""
    def crba(self, q: ArrayLike) -> _Array:
        """Joint-space inertia matrix H(q) (nv, nv)."""
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> _Array:
        """Inverse dynamics `H qddot + C qdot + g` (nv,)."""
    def bias_forces(self, q: ArrayLike, qd: ArrayLike) -> _Array:
        """`h(q, qdot) = C qdot + g` (nv,)."""
    def gravity_torques(self, q: ArrayLike) -> _Array:
        """`g(q)` (nv,)."""
    def cooperative_jacobians(self, q: ArrayLike) -> tuple[_Array, _Array]:
        """`(J_a, J_r)`, each (6, nv) (eq. 26-27)."""
    def cooperative_state(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Any]:
        """`pose` (p_a, q_a, p_r, q_r), `j_e` (12, nv), `v_e` (12,), `jdot_qdot` (12,),
        `tcp_jacobians` (12, nv)."""
    def manipulability(self, q: ArrayLike) -> tuple[float, float]:
        """`(w_1, w_2)` of the two arms."""
    def joint_limit_velocity(self, q: ArrayLike, gain: float) -> _Array:
        """Joint-limit avoidance velocity `qdot_0` (nv,) (eq. 30)."""
    def singularity_avoidance_velocity(self, q: ArrayLike, gain: float) -> _Array:
        """Singularity-avoidance velocity `qdot_0` (nv,) (eq. 30)."""
    def control_law(self, q: ArrayLike, qd: ArrayLike, reference: tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike],
                    reference_velocity: ArrayLike, reference_acceleration: ArrayLike, k: ArrayLike, d: ArrayLike,
                    k_f: ArrayLike, w_a: ArrayLike, lam: float, k_n: ArrayLike, f_desired: ArrayLike,
                    f_measured: ArrayLike, qd0: ArrayLike, damping_ratio: float | None = None) -> dict[str, Any]:
        """The bi-manual impedance control law (eq. 28-32): `tau` (nv,) [N m] saturated,
        `tau_raw`, `saturated`, `n_saturated`, `max_effort_ratio`, `error` (12,)."""

def absolute_relative(p1: ArrayLike, q1: ArrayLike, p2: ArrayLike, q2: ArrayLike) -> _CoopPose:
    """Eq. 1-5: `(p_a, q_a, p_r, q_r)` from the two arm poses."""
def arms_from_absolute_relative(p_a: ArrayLike, q_a: ArrayLike, p_r: ArrayLike, q_r: ArrayLike) -> _CoopPose:
    """The exact inverse of `absolute_relative`: `(p1, q1, p2, q2)`."""
def task_velocity(p1: ArrayLike, q1: ArrayLike, p2: ArrayLike, q2: ArrayLike, t: ArrayLike) -> _Array:
    """Extended velocity `v_e (12,)` from the TCP twists `[v1, w1, v2, w2]`."""
def force_map(p1: ArrayLike, q1: ArrayLike, p2: ArrayLike, q2: ArrayLike, f_tcp: ArrayLike) -> _Array:
    """Eq. 21-24: `F_e (12,) = [F_a, M_a, F_r, M_r]` [N, N m] from world TCP wrenches."""
def force_map_inverse(p1: ArrayLike, q1: ArrayLike, p2: ArrayLike, q2: ArrayLike, f_e: ArrayLike) -> _Array:
    """Inverse of `force_map`: TCP wrenches (12,) from the extended wrench."""
def damped_pseudo_inverse(h: ArrayLike, j: ArrayLike, lam: float) -> _Array:
    """Eq. 32: `H^-1 J^T (J H^-1 J^T + lam I)^-1` (nv, m)."""
def null_space_projector(h: ArrayLike, j: ArrayLike, lam: float) -> _Array:
    """`N = I - J^+ J` (nv, nv) with the pseudo-inverse of eq. 32."""
def adapt_stiffness(kappa: float, sigma: ArrayLike, floor: float) -> _Array:
    """Eq. 33-34: `K = max(kappa - sigma, floor)` elementwise [N/m]."""
def adapted_stiffness_matrix(kappa: float, sigma_a: ArrayLike, sigma_r: ArrayLike, floor: float, k_rot_a: float,
                             k_rot_r: float) -> _Array:
    """Eq. 33-34 in the 12 x 12 stiffness."""
