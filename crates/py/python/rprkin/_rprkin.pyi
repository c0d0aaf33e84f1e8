"""Type stubs of the rprkin extension module. All units SI (metres, radians, seconds)."""

from os import PathLike
from typing import Mapping, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt
from typing_extensions import disjoint_base

_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.float64]

__version__: str
__all__ = [
    "Arm4",
    "JointLimitError",
    "KinematicsError",
    "LiveServer",
    "NotConvergedError",
    "RenderError",
    "Rpr",
    "SerialChain",
    "Trajectory",
    "UnreachableError",
    "UrdfError",
    "_Arm",
    "__version__",
    "cartesian_trajectory",
    "gcode_trajectory",
    "joint_trajectory",
    "plot_joints",
    "record_mcap",
    "render",
    "serve",
]

class KinematicsError(ValueError):
    sample: Optional[int]
    """The 0-based trajectory sample that failed, or None."""
    time: Optional[float]
    """Its time in seconds, or None."""
    row: Optional[int]
    """The 0-based batch row that failed, or None."""

class JointLimitError(KinematicsError):
    joint: str
    index: int
    value: float
    lower: float
    upper: float
    unit: str
    """The unit of value, lower and upper: "rad" or "m"."""

class UnreachableError(KinematicsError):
    target: tuple[float, float, float]
    distance: Optional[float]
    """Metres outside the workspace; None when only the joint limits stand in the way."""
    joint: str
    index: int
    value: float
    lower: float
    upper: float
    unit: str

class NotConvergedError(KinematicsError):
    best_q: _FloatArray
    position_error: float
    orientation_error: float

class UrdfError(KinematicsError): ...
class RenderError(RuntimeError): ...

@disjoint_base
class _Arm:
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_kinds(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def limits(self) -> _FloatArray: ...
    def fk(self, q: _ArrayLike) -> _FloatArray: ...
    def fk_pose(self, q: _ArrayLike, frame: Optional[str] = None) -> _FloatArray: ...
    def fk_frames(self, q: _ArrayLike) -> _FloatArray: ...
    def fk_batch(self, qs: _ArrayLike) -> _FloatArray: ...
    def fk_pose_batch(self, qs: _ArrayLike) -> _FloatArray: ...
    def jacobian_batch(self, qs: _ArrayLike, frame: Optional[str] = None, reference: str = "local_world_aligned") -> _FloatArray: ...
    def jacobian(self, q: _ArrayLike, frame: Optional[str] = None, reference: str = "local_world_aligned") -> _FloatArray: ...
    def manipulability(self, q: _ArrayLike, axes: str = "all") -> float: ...
    def neutral(self) -> _FloatArray: ...
    def random_configuration(self, rng: Optional[Union[np.random.Generator, int]] = None, n: Optional[int] = None) -> _FloatArray: ...
    def validate(self, q: _ArrayLike) -> None: ...
    def to_urdf(self) -> str: ...

@final
class Rpr(_Arm):
    def __new__(cls, l1: float = 1.5, l2: float = 0.5, s_max: float = 2.5, limits: Optional[_ArrayLike] = None) -> "Rpr": ...
    def ik_all(self, point: _ArrayLike) -> list[_FloatArray]: ...
    def ik(self, point: _ArrayLike, current: Optional[_ArrayLike] = None) -> _FloatArray: ...
    def ik_batch(self, points: _ArrayLike, current: Optional[_ArrayLike] = None) -> tuple[_FloatArray, npt.NDArray[np.bool_]]: ...

@final
class Arm4(_Arm):
    def __new__(
        cls,
        d1: float = 0.15,
        l1: float = 0.05,
        l2: float = 0.20,
        l3: float = 0.30,
        l4: float = 0.0621,
        limits: Optional[_ArrayLike] = None,
    ) -> "Arm4": ...
    def ik_all(self, point: _ArrayLike, pitch: float) -> list[_FloatArray]: ...
    def ik(self, point: _ArrayLike, pitch: float, current: Optional[_ArrayLike] = None) -> _FloatArray: ...
    def ik_batch(
        self, points: _ArrayLike, pitches: _ArrayLike, current: Optional[_ArrayLike] = None
    ) -> tuple[_FloatArray, npt.NDArray[np.bool_]]: ...

@final
class SerialChain(_Arm):
    @staticmethod
    def from_urdf(
        path: Union[str, PathLike[str]],
        tip: Optional[str] = None,
        *,
        package_paths: Optional[Mapping[str, Union[str, PathLike[str]]]] = None,
        base: Optional[_ArrayLike] = None,
        tool: Optional[_ArrayLike] = None,
    ) -> "SerialChain": ...
    @staticmethod
    def from_urdf_string(
        xml: str,
        tip: Optional[str] = None,
        *,
        package_paths: Optional[Mapping[str, Union[str, PathLike[str]]]] = None,
        base: Optional[_ArrayLike] = None,
        tool: Optional[_ArrayLike] = None,
    ) -> "SerialChain": ...
    @staticmethod
    def _from_urdf_state(
        xml: str,
        tip: Optional[str],
        source: Optional[Union[str, PathLike[str]]],
        packages: Sequence[tuple[str, Union[str, PathLike[str]]]],
    ) -> "SerialChain": ...
    @staticmethod
    def _with_offsets_state(chain: "SerialChain", base: _ArrayLike, tool: _ArrayLike) -> "SerialChain": ...
    def with_offsets(self, *, base: Optional[_ArrayLike] = None, tool: Optional[_ArrayLike] = None) -> "SerialChain": ...
    @property
    def base(self) -> _FloatArray: ...
    @property
    def tool(self) -> _FloatArray: ...
    @property
    def mimic_joints(self) -> list[tuple[str, int, float, float]]: ...
    @staticmethod
    def from_dh(
        rows: Sequence[object],
        modified: bool = False,
        *,
        base: Optional[_ArrayLike] = None,
        tool: Optional[_ArrayLike] = None,
    ) -> "SerialChain": ...
    def ik_batch(
        self,
        targets: _ArrayLike,
        seeds: Optional[_ArrayLike] = None,
        *,
        position_only: bool = False,
        orientation_only: bool = False,
        position_tolerance: float = 1e-9,
        orientation_tolerance: float = 1e-9,
        max_iterations: int = 12,
        max_attempts: int = 100,
        rng_seed: int = 0,
        weights: Optional[_ArrayLike] = None,
        angular_margin: float = 0.0,
        linear_margin: float = 0.0,
    ) -> tuple[_FloatArray, npt.NDArray[np.bool_]]: ...
    def ik(
        self,
        target: _ArrayLike,
        *,
        seed: Optional[_ArrayLike] = None,
        position_only: bool = False,
        orientation_only: bool = False,
        position_tolerance: float = 1e-9,
        orientation_tolerance: float = 1e-9,
        max_iterations: int = 12,
        max_attempts: int = 100,
        rng_seed: int = 0,
        weights: Optional[_ArrayLike] = None,
        angular_margin: float = 0.0,
        linear_margin: float = 0.0,
    ) -> _FloatArray: ...

@final
class Trajectory:
    def __new__(cls, arm: _Arm, t: _ArrayLike, q: _ArrayLike, *, fps: Optional[float] = None) -> "Trajectory": ...
    def resample(self, arm: _Arm, *, frames: Optional[int] = None, fps: Optional[float] = None) -> "Trajectory": ...
    @staticmethod
    def concatenate(arm: _Arm, parts: Sequence["Trajectory"]) -> "Trajectory": ...
    @property
    def t(self) -> _FloatArray: ...
    @property
    def q(self) -> _FloatArray: ...
    @property
    def points(self) -> _FloatArray: ...
    @property
    def qd(self) -> _FloatArray: ...
    @property
    def qdd(self) -> _FloatArray: ...
    def __len__(self) -> int: ...

def joint_trajectory(
    arm: _Arm,
    q0: _ArrayLike,
    q1: Optional[_ArrayLike] = None,
    *,
    frames: Optional[int] = None,
    duration: Optional[float] = None,
    fps: float = 30.0,
    profile: str = "quintic",
    max_velocity: Optional[Sequence[float]] = None,
    max_acceleration: Optional[Sequence[float]] = None,
) -> Trajectory: ...
def cartesian_trajectory(
    arm: _Arm,
    p0: _ArrayLike,
    p1: _ArrayLike,
    *,
    pitch: Optional[tuple[float, float]] = None,
    current: Optional[_ArrayLike] = None,
    frames: Optional[int] = None,
    duration: Optional[float] = None,
    fps: float = 30.0,
    profile: str = "quintic",
) -> Trajectory: ...
def gcode_trajectory(
    arm: _Arm,
    program: Union[str, PathLike[str]],
    *,
    origin: Optional[_ArrayLike] = None,
    plane: str = "xy",
    pitch: Optional[float] = None,
    tolerance: float = 0.0001,
    rapid_speed: float = 0.1,
    fps: float = 30.0,
    max_velocity: Optional[Sequence[float]] = None,
    max_acceleration: Optional[Sequence[float]] = None,
) -> Trajectory: ...
def render(
    arm: _Arm,
    trajectory: Trajectory,
    out_dir: Union[str, PathLike[str]],
    *,
    size: Optional[tuple[int, int]] = None,
    gif: bool = True,
    fps: Optional[float] = None,
    view: str = "iso",
    zoom: float = 1.0,
    path: bool = True,
    triads: bool = False,
    plot: bool = True,
    video: Optional[str] = None,
    msaa: int = 4,
    devices: int = 0,
) -> list[str]: ...
def plot_joints(
    arm: _Arm,
    trajectory: Trajectory,
    path: Union[str, PathLike[str]],
) -> None: ...
def record_mcap(
    arm: _Arm,
    trajectory: Trajectory,
    path: Union[str, PathLike[str]],
    *,
    start_time: Optional[float] = None,
) -> None: ...

@final
class LiveServer:
    @property
    def port(self) -> int: ...
    @property
    def url(self) -> str: ...
    @property
    def running(self) -> bool: ...
    def stop(self) -> Optional[str]: ...
    def __enter__(self) -> "LiveServer": ...
    def __exit__(self, *_exc: object) -> None: ...

def serve(
    arm: _Arm,
    trajectory: Optional[Trajectory] = None,
    *,
    host: str = "127.0.0.1",
    port: int = 8765,
    start: Optional[_ArrayLike] = None,
    fps: float = 30.0,
    path: str = "joint",
    profile: str = "quintic",
    duration: Optional[float] = None,
    frames: Optional[int] = None,
    record: Optional[Union[str, PathLike[str]]] = None,
) -> LiveServer: ...
