# Type stubs of the Rust extension (python/src/lib.rs).
from os import PathLike
from typing import Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]

class Glide:
    """A steady glide and what it asks of the vehicle, in `sepiida trim`'s units."""

    @property
    def glide_path_deg(self) -> float: ...
    @property
    def speed_m_s(self) -> float: ...
    @property
    def angle_of_attack_deg(self) -> float: ...
    @property
    def pitch_deg(self) -> float: ...
    @property
    def net_heaviness_kg(self) -> float: ...
    @property
    def bladder_cm3(self) -> float: ...
    @property
    def r_p1_cm(self) -> float: ...
    @property
    def r_m_cm(self) -> float: ...
    @property
    def pwm(self) -> float: ...
    @property
    def horizontal_speed_m_s(self) -> float: ...
    @property
    def vertical_speed_m_s(self) -> float: ...
    @property
    def shortfalls(self) -> List[str]: ...
    @property
    def flyable(self) -> bool: ...

class RunSummary:
    """What a run did, in a few numbers."""

    @property
    def scenario(self) -> str: ...
    @property
    def vehicle(self) -> str: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def stop(self) -> str: ...
    @property
    def stop_kind(self) -> str: ...
    @property
    def pitch_min_deg(self) -> float: ...
    @property
    def pitch_max_deg(self) -> float: ...
    @property
    def time_outside_envelope_s(self) -> float: ...
    @property
    def time_drag_clamped_s(self) -> float: ...
    @property
    def steps(self) -> int: ...

def trim(
    glide_angle_deg: float,
    speed_m_s: float,
    vehicle: Optional[_Path] = None,
    *,
    vehicle_toml: Optional[str] = None,
) -> Glide: ...
def simulate(
    scenario: Optional[_Path] = None,
    vehicle: Optional[_Path] = None,
    *,
    scenario_toml: Optional[str] = None,
    vehicle_toml: Optional[str] = None,
) -> Tuple[Dict[str, npt.NDArray[np.float64]], Dict[str, str], RunSummary]: ...
def scenarios() -> List[str]: ...

_Column = Union[npt.NDArray[np.float64], npt.NDArray[np.uint64], List[Optional[str]]]
_SpecInfo = Dict[str, object]

def sweep(
    spec: Optional[_Path] = None,
    *,
    spec_toml: Optional[str] = None,
    base_dir: Optional[_Path] = None,
    shard: Optional[Tuple[int, int]] = None,
    threads: Optional[int] = None,
    out: Optional[_Path] = None,
) -> Tuple[Dict[str, _Column], _SpecInfo]: ...
def read_sweep(
    path: _Path,
    spec: Optional[_Path] = None,
    *,
    spec_toml: Optional[str] = None,
    base_dir: Optional[_Path] = None,
) -> Tuple[Dict[str, _Column], _SpecInfo]: ...
def merge_sweep(
    inputs: List[_Path],
    out: _Path,
    spec: Optional[_Path] = None,
    *,
    spec_toml: Optional[str] = None,
    base_dir: Optional[_Path] = None,
) -> int: ...
def shard_ranges(members: int, count: int) -> List[Tuple[int, int]]: ...

_Series = Tuple[str, List[npt.NDArray[np.float64]]]

def ident_glider(
    files: Optional[List[_Path]] = None,
    series: Optional[List[_Series]] = None,
    *,
    family: Optional[str] = None,
    model: str = "steady",
    free: Optional[List[str]] = None,
    fix: List[Tuple[str, float]] = ...,
    start: List[Tuple[str, float]] = ...,
    bounds: List[Tuple[str, float, float]] = ...,
    depth: Tuple[float, float] = (5.0, ...),
    score_depth: Optional[Tuple[float, float]] = None,
    min_pitch_deg: float = 0.0,
    pump_guard_s: float = 0.0,
    split: Optional[float] = None,
    fit_half: Optional[str] = None,
    added_mass: Tuple[float, float] = (0.2, 0.92),
    momentum: bool = False,
    rho0: Optional[float] = None,
    cache: Optional[_Path] = None,
    max_gap_s: float = 60.0,
) -> Dict[str, object]: ...
def predict_glider_w(
    series: _Series,
    *,
    family: str,
    parameters: List[Tuple[str, float]] = ...,
    model: str = "steady",
    added_mass: Tuple[float, float] = (0.2, 0.92),
    momentum: bool = False,
    rho0: Optional[float] = None,
) -> Dict[str, npt.NDArray[np.float64]]: ...
def ident_vehicle(
    files: List[_Path],
    *,
    vehicle: Optional[_Path] = None,
    vehicle_toml: Optional[str] = None,
    free: Optional[List[str]] = None,
    channels: Optional[List[str]] = None,
    pitch_sigma_deg: float = 0.1,
    rate_sigma_deg_s: float = ...,
    mass_sigma_cm: float = 0.03,
    step_s: float = 0.01,
) -> Dict[str, object]: ...
