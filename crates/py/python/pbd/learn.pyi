"""Learning from observation and refinement (pbd-learn): demonstrations, the LfO pipeline
(steps 1-8, paper section II), the refinement's blend (eq. 19-20), tangents (eq. 18), the
environment-stiffness estimator (eq. 25) and the `W_a` schedule. Dicts hold `(K,)`, `(K, 3)`
positions [m] and `(K, 4)` quaternions (w, x, y, z) keyed `times, p_a, q_a, p_r, q_r, p1, q1,
p2, q2` unless said otherwise."""

import os
from typing import Any, final


import numpy as np
from numpy.typing import ArrayLike, NDArray

from pbd.dmp import BimanualDmp, PhaseSignal

__all__ = ["Demo", "DemoSet", "Learned", "read_demo", "parse_demo", "read_demo_dir", "generate", "observe_demo", "learn", "evaluate_skill", "run_embedded_demo", "blend", "tangents", "w_a_schedule", "StiffnessEstimator", "Skill", "Segment", "GripperEvent", "InitialConfiguration", "Refinement", "load_skill", "SKILL_FORMAT_VERSION", "DEMO_FORMAT_VERSION", "HOME_Q"]

_Array = NDArray[np.float64]
_Path = str | os.PathLike[str]
_CoopPath = tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike]

#: versions of the demo and skill file formats this wheel writes
DEMO_FORMAT_VERSION: int
SKILL_FORMAT_VERSION: int
#: the plant's home configuration (15 joints, rad)
HOME_Q: list[float]

@final
class Demo:
    """One demonstration: time stamps, 8 joint angles per sample, the subject's arm model."""

    @property
    def name(self) -> str: ...
    @property
    def subject(self) -> str: ...
    @property
    def times(self) -> _Array:
        """Time stamps (K,) [s]."""
    @property
    def angles(self) -> _Array:
        """Joint angles (K, 8): left theta_1..4, right theta_1..4 [rad]."""
    @property
    def upper_arm(self) -> tuple[float, float]:
        """`(left, right)` upper-arm lengths [m]."""
    @property
    def forearm(self) -> tuple[float, float]:
        """`(left, right)` forearm lengths, elbow to grasp point [m]."""
    def duration(self) -> float:
        """[s]."""
    def wrist_poses(self) -> dict[str, _Array]:
        """Wrist poses from the human model, robot base frame: `p1, q1, p2, q2`."""
    def to_text(self) -> str:
        """The demonstration in the `pbd-demo` text format."""
    def save(self, path: _Path) -> None: ...

@final
class DemoSet:
    """A synthetic demo set with its ground truth."""

    @property
    def demos(self) -> list[Demo]: ...
    @property
    def seed(self) -> int: ...
    def truth_boundaries(self) -> list[float]:
        """Ground-truth segment boundaries on the nominal time axis [s]."""
    def truth(self) -> list[dict[str, _Array]]:
        """Each demo's intended TCP poses (`times, p1, q1, p2, q2`)."""
    def canonical(self, rate: float = 100.0) -> dict[str, _Array]:
        """The canonical task (no warps, no deviations) sampled at `rate` [Hz]."""
    def score(self, learned: Learned) -> dict[str, Any]:
        """A learned skill's errors against this set's ground truth."""
    def save(self, path: _Path) -> None:
        """Writes the `.demo` files and `truth.json` into the folder `path`."""

@final
class Learned:
    """Everything the pipeline computed."""

    def observed(self) -> list[dict[str, Any]]:
        """Each demo after steps 1-2 (as `observe_demo`)."""
    def aligned(self) -> list[dict[str, _Array]]:
        """Step 3: every demo on the reference samples, with its aligned times."""
    def nominal(self) -> dict[str, _Array]:
        """Step 4: the nominal mean before smoothing, with the spread (`spread_p_a` (M, 3), ...)."""
    def smoothed(self) -> dict[str, _Array]:
        """Step 5: the smoothed nominal (what the DMPs encode)."""
    def segments(self) -> list[dict[str, Any]]:
        """Step 6: `label, t_start, t_end, x_start, x_end`."""
    def rollout(self, dt: float = 0.01) -> dict[str, _Array]:
        """Step 7: the DMP played at nominal speed every `dt` [s]."""
    def initial_configuration(self) -> dict[str, Any]:
        """Step 8: the initial configuration and its figures."""
    def timings(self) -> dict[str, float]:
        """Wall time of each stage [s]."""
    @property
    def skill(self) -> Skill:
        """The learned skill (as `save` writes it)."""
    def dmp_json(self) -> str:
        """The bi-manual SS-DMP alone (`pbd.dmp.BimanualDmp.from_json` reads it)."""
    def skill_json(self) -> str:
        """The skill file (JSON text)."""
    def save(self, path: _Path) -> None:
        """Writes the skill file."""

@final
class StiffnessEstimator:
    """The environment-stiffness estimator of eq. 25 (exponentially weighted least squares over
    the last `window` samples, forgetting factor `alpha_s`)."""

    def __new__(cls, alpha_s: float = 0.95, window: int = 40, contact_force: float = 2.0,
                min_displacement: float = 1e-4) -> StiffnessEstimator: ...
    def update(self, p: ArrayLike, f: ArrayLike) -> _Array:
        """Adds one sample (position (3,) [m], force on the environment (3,) [N]); returns the
        diagonal stiffness estimate (3,) [N/m]."""
    def run(self, p: ArrayLike, f: ArrayLike) -> _Array:
        """`update` over `(N, 3)` positions and forces; the `(N, 3)` estimates."""
    @property
    def contact_onset(self) -> tuple[float, float, float] | None:
        """Where contact was detected [m], or None."""

def generate(seed: int = 1, n_demos: int = 5) -> DemoSet:
    """`n_demos` synthetic demonstrations of the reference task with their ground truth."""
def parse_demo(text: str, name: str = "<string>") -> Demo:
    """Parses demonstration text."""
def read_demo(path: _Path) -> Demo:
    """Reads a `.demo` file."""
def read_demo_dir(path: _Path) -> list[Demo]:
    """Reads every `*.demo` file of a folder, in name order."""
def observe_demo(demo: Demo, *, rate: float = 30.0) -> dict[str, Any]:
    """Steps 1-2 for one demo (outlier filter, resampling at `rate` [Hz], eq. 1-5), with
    `outliers`."""
def learn(demos: list[Demo], *, urdf: _Path | None = None, rate: float = 30.0, n_basis: int = 80,
          smoothing: float = 0.1) -> Learned:
    """Runs the whole pipeline on a list of demos (steps 1-8)."""
def evaluate_skill(skill_json: str, truth_path: _Path) -> dict[str, Any]:
    """Scores a skill file (JSON text) against a demo set's `truth.json`."""
def run_embedded_demo(demo_dir: _Path | None = None, output: _Path | None = None) -> dict[str, Any]:
    """The embedded default demos -> skill file -> its errors at the two insertion points."""
def blend(nominal: _CoopPath, measured: _CoopPath, zeta: float = 0.8,
          zeta_relative: float | None = None) -> dict[str, _Array]:
    """Eq. 19-20 (corrected) per arm for a whole path `(p_a, q_a, p_r, q_r)`; with
    `zeta_relative` the relative task takes that weight instead, arm 1 kept (the joined parts)."""
def tangents(path: _CoopPath, min_step: float = 0.03) -> _Array:
    """Eq. 18's path directions per sample, `(K, 12)`."""
def w_a_schedule(times: ArrayLike, f_a: ArrayLike, *, onset_force: float = 5.0, median_s: float = 0.3,
                 lead_s: float = 0.5, ramp_s: float = 2.0, low: float = 0.05) -> _Array | None:
    """The `W_a` schedule (K,) at nominal times `times` [s] from `|F_a|` [N]; None without
    absolute contact."""

@final
class Segment:
    """One segment of the task plan."""

    @property
    def label(self) -> str:
        """The segment's name (`approach`, `insert_relative`, ...)."""
    @property
    def t_start(self) -> float:
        """Start on the nominal time axis [s]."""
    @property
    def t_end(self) -> float:
        """End on the nominal time axis [s]."""
    @property
    def x_start(self) -> float:
        """Phase at the start (eq. 10; `x_start > x_end`)."""
    @property
    def x_end(self) -> float:
        """Phase at the end."""

@final
class GripperEvent:
    """A gripper command along the task."""

    @property
    def x(self) -> float:
        """Phase at which the command is given (eq. 10)."""
    @property
    def t(self) -> float:
        """Nominal time [s]."""
    @property
    def arm(self) -> str:
        """`"left"`, `"right"` or `"both"`."""
    @property
    def action(self) -> str:
        """`"open"` or `"close"`."""

@final
class InitialConfiguration:
    """The robot's initial configuration and what it achieves along the learned task."""

    @property
    def joint_names(self) -> list[str]:
        """Joint names, the order of `q` and of `posture`'s columns."""
    @property
    def q(self) -> _Array:
        """Joint positions (n,) [rad]."""
    def by_name(self) -> dict[str, float]:
        """`{joint name: position [rad]}`, in `joint_names` order."""
    @property
    def posture(self) -> _Array:
        """The joint path the configuration search tracked along the task (P, n) [rad]."""
    @property
    def posture_phases(self) -> _Array:
        """Phase of each `posture` row (P,), decreasing from 1."""
    @property
    def min_limit_margin_deg(self) -> float:
        """Smallest joint-limit margin over the task [deg]."""
    @property
    def tightest_joint(self) -> str:
        """The joint with the smallest margin."""
    @property
    def min_manipulability(self) -> float:
        """Smallest arm manipulability over the task."""
    @property
    def manipulability_threshold(self) -> float:
        """The manipulability the search required."""
    @property
    def min_alignment_margin_deg(self) -> float | None:
        """Smallest distance from a shoulder, elbow or wrist alignment over the task [deg]."""
    @property
    def max_position_error(self) -> float:
        """Largest tool position error over the task [m]."""
    @property
    def max_orientation_error_deg(self) -> float:
        """Largest tool orientation error over the task [deg]."""
    @property
    def candidates(self) -> tuple[int, int]:
        """Candidates the search tried, and how many were feasible."""
    @property
    def search_margin_deg(self) -> float | None:
        """The joint-limit margin the search kept while tracking [deg] (None in older skills)."""

@final
class Refinement:
    """What kinesthetic refinement adds: `nu(x)` (eq. 16, 1-D), forces and torques along the
    phase (eq. 21-24, 12-D: `F_a, M_a, F_r, M_r` [N, N m]), the environment stiffness (eq. 25,
    6-D [N/m]), the `W_a` schedule (6-D, in [0, 1]) and the refinement cycles (eq. 19-20)."""

    def __new__(cls, *, nu: PhaseSignal | None = None, force: PhaseSignal | None = None,
                stiffness: PhaseSignal | None = None, w_a: PhaseSignal | None = None,
                cycles: int = 0) -> Refinement: ...
    @property
    def nu(self) -> PhaseSignal | None:
        """The learned speed profile `nu(x)` (eq. 16), or None (`nu = 1`)."""
    @nu.setter
    def nu(self, value: PhaseSignal | None) -> None: ...
    @property
    def force(self) -> PhaseSignal | None:
        """Absolute and relative forces and torques along the phase (12-D), or None."""
    @force.setter
    def force(self, value: PhaseSignal | None) -> None: ...
    @property
    def stiffness(self) -> PhaseSignal | None:
        """The environment stiffness along the phase (6-D) [N/m], or None."""
    @stiffness.setter
    def stiffness(self, value: PhaseSignal | None) -> None: ...
    @property
    def w_a(self) -> PhaseSignal | None:
        """The absolute-task weight `W_a` along the phase (6-D), or None."""
    @w_a.setter
    def w_a(self, value: PhaseSignal | None) -> None: ...
    @property
    def cycles(self) -> int:
        """Refinement cycles applied (eq. 19-20)."""
    @cycles.setter
    def cycles(self, value: int) -> None: ...
    def to_json(self) -> str:
        """The refinement as JSON (the skill file's `refinement` object)."""
    @staticmethod
    def from_json(text: str) -> Refinement:
        """Parses a skill file's `refinement` object."""
    def __copy__(self) -> Refinement: ...
    def __deepcopy__(self, memo: dict[int, Any], /) -> Refinement: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickles as the JSON form."""

@final
class Skill:
    """A learned bi-manual skill: SS-DMPs (eq. 1-16), task plan, gripper events, spread,
    initial configuration and what refinement added. Edits that would make the file invalid
    raise `ValueError` and change nothing."""

    @staticmethod
    def from_json(text: str) -> Skill:
        """Parses a skill file's text (format and version checked, every field validated)."""
    @staticmethod
    def load(path: _Path) -> Skill:
        """Reads a skill file (errors name the file and the field)."""
    def to_json(self) -> str:
        """The skill file's text (pretty-printed JSON)."""
    def save(self, path: _Path) -> None:
        """Writes the skill file."""
    def __copy__(self) -> Skill: ...
    def __deepcopy__(self, memo: dict[int, Any], /) -> Skill: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickles as the JSON form."""
    @property
    def format_version(self) -> int:
        """Version of the skill file format."""
    @property
    def tau(self) -> float:
        """Nominal duration of the task [s]."""
    @property
    def dmp(self) -> BimanualDmp:
        """The bi-manual SS-DMP (a copy, at its start state); assigning one replaces it."""
    @dmp.setter
    def dmp(self, value: BimanualDmp) -> None: ...
    @property
    def segments(self) -> list[Segment]:
        """The task plan, in order."""
    def segment(self, label: str) -> Segment:
        """The segment labelled `label` (`KeyError` naming the labels there are)."""
    @property
    def gripper(self) -> list[GripperEvent]:
        """Gripper commands along the phase."""
    @property
    def initial_configuration(self) -> InitialConfiguration:
        """Where the robot starts and what that start achieves along the task."""
    @property
    def refinement(self) -> Refinement:
        """What kinesthetic refinement added (a copy: assign the edited copy back)."""
    @refinement.setter
    def refinement(self, value: Refinement) -> None: ...
    @property
    def is_refined(self) -> bool:
        """Whether refinement added a speed, force, stiffness or `W_a` profile."""
    @property
    def spread(self) -> dict[str, _Array]:
        """The demonstrations' spread per phase: `phase, time, p_a, p_r, q_a, q_r, time_spread`."""
    @property
    def provenance(self) -> dict[str, Any]:
        """Where the skill came from (tool, version, demonstrations, settings, robot)."""

def load_skill(path: _Path) -> Skill:
    """Reads a skill file (`Skill.load`)."""
