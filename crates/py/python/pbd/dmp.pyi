"""Speed-scaled DMPs (pbd-dmp, eq. 6-16): each class holds a forward DMP and its time-reversed
twin (footnote 2), played one step at a time with a speed scale `nu` (negative: backwards)."""

from typing import Any, Literal, final


import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["CartesianDmp", "BimanualDmp", "VectorDmp", "PhaseSignal", "FORMAT_VERSION"]

_Array = NDArray[np.float64]

#: version of the JSON the classes read and write
FORMAT_VERSION: int

@final
class VectorDmp:
    """An N-dimensional SS-DMP."""

    @staticmethod
    def fit(times: ArrayLike, values: ArrayLike, *, n_basis: int = 50, alpha_z: float = 48.0,
            alpha_x: float = 2.0, regularization: float = 1e-10) -> VectorDmp:
        """Fits forward and reverse DMPs to `times (K,)` [s] and `values (K, D)`."""
    @staticmethod
    def from_json(text: str) -> VectorDmp: ...
    def __copy__(self) -> VectorDmp:
        """A copy of the model and its integration state."""
    def __deepcopy__(self, memo: dict[int, Any], /) -> VectorDmp: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickled as the JSON file format: the unpickled DMP starts at phase 1."""
    @staticmethod
    def load(path: str) -> VectorDmp: ...
    def save(self, path: str) -> None: ...
    def to_json(self) -> str: ...
    def reset(self) -> None:
        """Back to the start pose at phase 1."""
    def step(self, dt: float, nu: float) -> float:
        """Advances by `dt` [s] at speed scale `nu`; returns the new phase."""
    def rollout(self, dt: float, nu: ArrayLike) -> tuple[_Array, _Array]:
        """`(phases (K+1,), values (K+1, D))` from the start, one step of `dt` per entry of `nu`."""
    def weights(self, reverse: bool = False) -> _Array:
        """Forcing weights (D, N)."""
    @property
    def direction(self) -> Literal["forward", "reverse"]: ...
    @property
    def final_phase(self) -> float: ...
    @property
    def phase(self) -> float: ...
    @property
    def tau(self) -> float:
        """Duration of the demonstration [s]."""
    @property
    def values(self) -> _Array:
        """Current values (D,)."""

@final
class CartesianDmp:
    """A Cartesian pose SS-DMP (position + quaternion on one phase)."""

    @staticmethod
    def fit(times: ArrayLike, positions: ArrayLike, orientations: ArrayLike, *, n_basis: int = 50,
            alpha_z: float = 48.0, alpha_x: float = 2.0, regularization: float = 1e-10) -> CartesianDmp:
        """Fits forward and reverse DMPs to `times (K,)` [s], `positions (K, 3)` [m],
        `orientations (K, 4)` (w, x, y, z; unit within 1e-6)."""
    @staticmethod
    def from_json(text: str) -> CartesianDmp: ...
    def __copy__(self) -> CartesianDmp:
        """A copy of the model and its integration state."""
    def __deepcopy__(self, memo: dict[int, Any], /) -> CartesianDmp: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickled as the JSON file format: the unpickled DMP starts at phase 1."""
    @staticmethod
    def load(path: str) -> CartesianDmp: ...
    def save(self, path: str) -> None: ...
    def to_json(self) -> str: ...
    def reset(self) -> None:
        """Back to the start pose at phase 1."""
    def step(self, dt: float, nu: float) -> float:
        """Advances by `dt` [s] at speed scale `nu`; returns the new phase."""
    def rollout(self, dt: float, nu: ArrayLike) -> tuple[_Array, _Array, _Array]:
        """`(phases (K+1,), positions (K+1, 3), orientations (K+1, 4))` from the start."""
    def weights(self, reverse: bool = False) -> _Array:
        """Forcing weights (6, N): position x, y, z, orientation x, y, z."""
    @property
    def direction(self) -> Literal["forward", "reverse"]: ...
    @property
    def final_phase(self) -> float: ...
    @property
    def phase(self) -> float: ...
    @property
    def tau(self) -> float:
        """Duration of the demonstration [s]."""
    @property
    def position(self) -> _Array:
        """Current position (3,) [m]."""
    @property
    def orientation(self) -> _Array:
        """Current orientation (4,) (w, x, y, z)."""
    @property
    def velocity(self) -> _Array:
        """Linear velocity (3,) [m/s] of the last step."""
    @property
    def angular_velocity(self) -> _Array:
        """World-frame angular velocity (3,) [rad/s] of the last step."""

@final
class BimanualDmp:
    """The bi-manual task SS-DMP: absolute and relative Cartesian poses on one phase."""

    @staticmethod
    def fit(times: ArrayLike, absolute_positions: ArrayLike, absolute_orientations: ArrayLike,
            relative_positions: ArrayLike, relative_orientations: ArrayLike, *, n_basis: int = 50,
            alpha_z: float = 48.0, alpha_x: float = 2.0, regularization: float = 1e-10) -> BimanualDmp:
        """Fits forward and reverse DMPs to `times (K,)` and the absolute and relative poses
        (positions (K, 3) [m], orientations (K, 4))."""
    @staticmethod
    def from_json(text: str) -> BimanualDmp: ...
    def __copy__(self) -> BimanualDmp:
        """A copy of the model and its integration state."""
    def __deepcopy__(self, memo: dict[int, Any], /) -> BimanualDmp: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickled as the JSON file format: the unpickled DMP starts at phase 1."""
    @staticmethod
    def load(path: str) -> BimanualDmp: ...
    def save(self, path: str) -> None: ...
    def to_json(self) -> str: ...
    def reset(self) -> None:
        """Back to the start pose at phase 1."""
    def step(self, dt: float, nu: float) -> float:
        """Advances by `dt` [s] at speed scale `nu`; returns the new phase."""
    def pose(self) -> tuple[_Array, _Array, _Array, _Array]:
        """`(absolute_position (3,), absolute_orientation (4,), relative_position (3,),
        relative_orientation (4,))`."""
    def rollout(self, dt: float, nu: ArrayLike) -> tuple[_Array, _Array, _Array, _Array, _Array]:
        """`(phases (K+1,), absolute_positions, absolute_orientations, relative_positions,
        relative_orientations)` from the start, one step of `dt` per entry of `nu`."""
    def weights(self, reverse: bool = False) -> _Array:
        """Forcing weights (12, N): absolute position, orientation, relative position, orientation."""
    @property
    def direction(self) -> Literal["forward", "reverse"]: ...
    @property
    def final_phase(self) -> float: ...
    @property
    def phase(self) -> float: ...
    @property
    def tau(self) -> float:
        """Duration of the demonstration [s]."""

@final
class PhaseSignal:
    """A phase-indexed RBF signal: the speed profile `nu(x)` (eq. 16), force or stiffness
    profiles."""

    @staticmethod
    def fit(phases: ArrayLike, values: ArrayLike, *, n_basis: int = 30, alpha_x: float = 2.0,
            regularization: float = 1e-10) -> PhaseSignal:
        """Fits `values` `(K,)` or `(K, D)` at `phases` `(K,)` in (0, 1]."""
    @staticmethod
    def constant(value: float | ArrayLike, *, n_basis: int = 30, alpha_x: float = 2.0) -> PhaseSignal:
        """A signal equal to `value` at every phase: a number (1-D signal) or a `(D,)` vector."""
    @staticmethod
    def from_json(text: str) -> PhaseSignal: ...
    def __copy__(self) -> PhaseSignal: ...
    def __deepcopy__(self, memo: dict[int, Any], /) -> PhaseSignal: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickled as its JSON form."""
    def to_json(self) -> str: ...
    def eval(self, x: float) -> _Array:
        """The signal at phase `x`, shape `(D,)`."""
    def eval_many(self, phases: ArrayLike) -> _Array:
        """The signal at each phase, shape `(K, D)`."""
    @property
    def dim(self) -> int:
        """Dimension `D`."""
