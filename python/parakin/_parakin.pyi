# SPDX-License-Identifier: BSD-3-Clause
"""Type stubs of the compiled module parakin._parakin (python/src/). Shapes in the comments:
B branches (3, or 4 for the 3-4 form), M assembly modes, N samples. Lengths in the model's
unit, angles in radians, poses 4x4 T_0P in F0."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
Sensing = Union[str, ArrayLike]  # "111/110/001" or a (B, 3) bool array

__version__: str
HAVE_CALIBRATION: bool
FDP_STATUS: Tuple[str, ...]
SENSING_CASES: Tuple[str, ...]
FOUR_BRANCH_METHODS: Tuple[str, ...]
FAULT_MODES: Tuple[str, ...]
FAULT_STATUSES: Tuple[str, ...]
FAULT_REASONS: Tuple[str, ...]
FLAGS: Dict[str, int]

class ModelFileError(ValueError): ...
class CountsLogError(ValueError): ...
class CalibrationError(ValueError): ...
class SingularityError(ArithmeticError): ...

class _ModelBase:
    name: str
    @property
    def unit(self) -> str: ...
    @property
    def metres_per_unit(self) -> float: ...
    @property
    def branch_names(self) -> List[str]: ...
    @property
    def attachment_points(self) -> Array: ...  # (B, 3) in F_P
    @property
    def joint_limits(self) -> Array: ...  # (B, 3, 2)
    @property
    def joint_types(self) -> List[List[str]]: ...
    @property
    def sensor_channels(self) -> npt.NDArray[np.int32]: ...  # (B, 3), -1 none
    @property
    def T_PE(self) -> Array: ...  # (4, 4)
    def to_yaml(self) -> str: ...
    def save(self, path: str) -> None: ...
    def __copy__(self) -> Any: ...
    def __deepcopy__(self, memo: dict) -> Any: ...

class Model(_ModelBase):
    def __init__(self, other: Model) -> None: ...
    @staticmethod
    def builtin(name: str) -> Model: ...
    @staticmethod
    def from_file(path: str) -> Model: ...
    @staticmethod
    def from_yaml(text: str, source: str = "<string>") -> Model: ...
    def parameter_names(self) -> List[str]: ...
    def parameters(self) -> Dict[str, float]: ...
    def __getitem__(self, name: str) -> float: ...
    def __setitem__(self, name: str, value: float) -> None: ...
    @property
    def base_transforms(self) -> Array: ...  # (3, 4, 4) T_0B
    @property
    def length_scale(self) -> float: ...

class FourBranchModel(_ModelBase):
    @staticmethod
    def from_file(path: str) -> FourBranchModel: ...
    @staticmethod
    def from_yaml(text: str, source: str = "<string>") -> FourBranchModel: ...
    def view(self, c: int) -> Model: ...

def model_names() -> List[str]: ...
def load_model(name_or_path: str) -> Union[Model, FourBranchModel]: ...

class _Answer:
    @property
    def status(self) -> str: ...
    @property
    def ok(self) -> bool: ...
    @property
    def degenerate(self) -> bool: ...
    @property
    def poses(self) -> Array: ...  # (M, 4, 4)
    @property
    def points(self) -> Array: ...  # (M, B, 3)
    @property
    def joints(self) -> Array: ...  # (M, B, 3)
    @property
    def residuals(self) -> Array: ...  # (M,)
    @property
    def approximate(self) -> npt.NDArray[np.bool_]: ...  # (M,)
    def __len__(self) -> int: ...

class FdpResult(_Answer):
    @property
    def sensing_case(self) -> str: ...

class FourBranchFdpResult(_Answer):
    @property
    def method(self) -> str: ...

class FdpBatch:
    offsets: npt.NDArray[np.int64]  # (N + 1,)
    counts: npt.NDArray[np.int64]  # (N,)
    status: npt.NDArray[np.uint8]  # (N,) index into FDP_STATUS
    sensing: npt.NDArray[np.uint8]  # (N,) index into SENSING_CASES / FOUR_BRANCH_METHODS
    degenerate: npt.NDArray[np.bool_]  # (N,)
    poses: Array  # (M, 4, 4)
    points: Array  # (M, B, 3)
    joints: Array  # (M, B, 3)
    residuals: Array  # (M,)
    approximate: npt.NDArray[np.bool_]  # (M,)
    def __len__(self) -> int: ...
    def modes(self, n: int) -> slice: ...

def fdp(model: Model, q: ArrayLike, sensed: Sensing, miss_tolerance: Optional[float] = None,
        joint_limits: bool = True) -> FdpResult: ...
def fdp_batch(model: Model, q: ArrayLike, sensed: Sensing, miss_tolerance: Optional[float] = None,
              joint_limits: bool = True) -> FdpBatch: ...
def fdp_four(model: FourBranchModel, q: ArrayLike, sensed: Sensing, miss_tolerance: Optional[float] = None,
             joint_limits: bool = True) -> FourBranchFdpResult: ...
def fdp_four_batch(model: FourBranchModel, q: ArrayLike, sensed: Sensing, miss_tolerance: Optional[float] = None,
                   joint_limits: bool = True) -> FdpBatch: ...
def miss_tolerance_for_noise(model: Model, joint_sigma: float, k: float = 4.0) -> float: ...
def ik(model: Model, pose: ArrayLike, joint_limits: bool = True) -> List[Array]: ...  # 3 x (K_i, 3)
def branch_end(model: Model, branch: int, q_i: ArrayLike) -> Array: ...  # (3,)
@overload
def branch_ends(model: Model, q: ArrayLike) -> Array: ...  # (3, 3) or (N, 3, 3)
@overload
def branch_ends(model: FourBranchModel, q: ArrayLike) -> Array: ...  # (4, 3)
def branch_frames(model: Model, branch: int, q_i: ArrayLike) -> Array: ...  # (4, 4, 4)
def platform_pose(model: Model, points: ArrayLike) -> Array: ...  # (4, 4)
def pose(rpy: ArrayLike, position: ArrayLike) -> Array: ...  # (4, 4)
def rpy(pose: ArrayLike) -> Array: ...  # (3,)

class WrenchSystem:
    @property
    def lines(self) -> Array: ...  # (6, K)
    @property
    def labels(self) -> List[Tuple[int, int, str]]: ...
    @property
    def scaled(self) -> Array: ...  # (6, K')
    @property
    def centre(self) -> Array: ...
    @property
    def length(self) -> float: ...
    @property
    def degenerate(self) -> List[bool]: ...
    @property
    def rank(self) -> int: ...
    @property
    def singular_values(self) -> Array: ...  # (6,)
    @property
    def index(self) -> float: ...
    @property
    def twists(self) -> Array: ...  # (6 - rank, 6)

class FourBranchWrenchSystem(WrenchSystem): ...

@overload
def wrench_system(model: Model, q: ArrayLike, actuated: Sensing) -> WrenchSystem: ...
@overload
def wrench_system(model: FourBranchModel, q: ArrayLike, actuated: Sensing) -> FourBranchWrenchSystem: ...
@overload
def conditioning_index(model: Model, q: ArrayLike, actuated: Sensing) -> Union[float, Array]: ...
@overload
def conditioning_index(model: FourBranchModel, q: ArrayLike, actuated: Sensing) -> float: ...
def branch_screws(model: Model, branch: int, q_i: ArrayLike) -> Dict[str, Array]: ...
def branch_jacobian(model: Model, branch: int, q_i: ArrayLike) -> Array: ...  # (3, 3)
def inverse_velocity(model: Model, q: ArrayLike, twist: ArrayLike) -> Array: ...  # (3, 3)
def forward_velocity(model: Model, q: ArrayLike, qdot: ArrayLike, sensed: Sensing) -> Array: ...  # (6,)
def forward_statics(model: Model, q: ArrayLike, actuated: Sensing, tau: ArrayLike) -> Array: ...  # (6,)
def inverse_statics(model: Model, q: ArrayLike, actuated: Sensing, wrench: ArrayLike) -> Array: ...  # (3, 3)

class Log:
    def __init__(self, counts: ArrayLike, t_s: Optional[ArrayLike] = None, status: Optional[ArrayLike] = None,
                 fixture: Optional[ArrayLike] = None) -> None: ...
    counts: Array  # (N, 32), NaN missing
    status: npt.NDArray[np.uint8]  # (N, 32)
    t_s: Array  # (N,)
    fixture: Optional[Array]  # (N, 6)
    joints: Optional[Array]  # (N, 3, 3)
    poses: Optional[Array]  # (N, 4, 4)
    rate_hz: float
    warning: str
    def save(self, path: str) -> None: ...
    def __len__(self) -> int: ...

def load_log(path: str) -> Log: ...
def simulate(model: Model, poses: int = 0, fixture: bool = False, noise_counts: float = 0.7,
             samples_averaged: int = 20, quantise: bool = True, seed: int = 1, hold: int = 0,
             move: int = 25) -> Log: ...
def counts_from_joints(model: Model, q: ArrayLike) -> Array: ...  # (N, 32)

class Settings:
    def __init__(self, **kwargs: Any) -> None: ...
    filter_window: int
    monitor: bool
    noise_counts: float
    false_alarm: float
    edge_sigma_m: float
    rest_pose: List[float]
    near_uncertainty: float
    near_uncertainty_clear: float
    mode_ambiguity_m: float
    hold_cycles: int
    deadman_button: int
    layout: Optional[str]
    span: Tuple[float, float, float]
    button_channels: List[int]
    button_threshold: float

class Estimator:
    @overload
    def __init__(self, model: Model, settings: Settings = ...) -> None: ...
    @overload
    def __init__(self, model: FourBranchModel, settings: Settings = ...) -> None: ...
    def step(self, counts: ArrayLike, t_s: float = 0.0, status: Optional[ArrayLike] = None) -> Dict[str, Any]: ...
    def hold(self) -> Dict[str, Any]: ...
    def run(self, log: Log) -> Dict[str, np.ndarray]: ...
    def reset(self) -> None: ...
    @property
    def filtered_counts(self) -> Array: ...  # (4, 3)
    @property
    def settings(self) -> Settings: ...

def calibrate(model: Model, log: Log, level: str = "improved", free: str = "", fix: str = "",
              objective: str = "distances", fixture_mount: bool = False, max_iterations: int = 200,
              max_starts: int = 8, joint_level: bool = False) -> Dict[str, Any]: ...
