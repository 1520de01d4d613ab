"""Identification from Python: ``sepiida ident glider`` and ``sepiida ident vehicle``.

The fit is the Rust library's (``sepiida-ident``'s ``fit_glider``), the function the command
line runs, so the numbers are the command's to the last digit. This module only turns
paths, dicts and DataFrames into its arguments and its answer into a :class:`GliderFit`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from sepiida._sepiida import ident_glider as _ident_glider
from sepiida._sepiida import ident_vehicle as _ident_vehicle
from sepiida._sepiida import predict_glider_w as _predict_glider_w

if TYPE_CHECKING:
    import pandas

#: The columns of a flight series (SI units), in the order the fit takes them.
FLIGHT_COLUMNS = (
    "time_s",
    "pressure_pa",
    "pitch_rad",
    "buoyancy_change_m3",
    "temperature_c",
    "density_kg_m3",
)

PathLike = Union[str, "os.PathLike[str]"]
Window = Tuple[Optional[float], Optional[float]]


@dataclass(frozen=True)
class FittedParameter:
    """One parameter after the fit (SI units).

    ``status`` is ``"free"``, ``"fixed"``, ``"at low"`` or ``"at high"`` (a free parameter
    that ended on its lower or upper bound; ``at_bound`` says ``"lower"``/``"upper"``).
    ``std_error`` is None for fixed parameters, parameters on a bound, and when the data
    cannot constrain the free ones (singular JᵀJ). ``start`` is the value the fit started
    from; ``basestation`` the Seaglider basestation's own value, where its files store one.
    """

    name: str
    unit: str
    value: float
    std_error: Optional[float]
    status: str
    free: bool
    at_bound: Optional[str]
    lower: float
    upper: float
    start: float
    basestation: Optional[float]


#: Units of the columns of :attr:`GliderFit.series`.
SERIES_UNITS = {
    "series": "",
    "time_s": "s",
    "depth_m": "m",
    "pressure_pa": "Pa",
    "pitch_rad": "rad",
    "buoyancy_change_m3": "m3",
    "temperature_c": "degC",
    "density_kg_m3": "kg/m3",
    "w_measured_m_s": "m/s",
    "w_model_m_s": "m/s",
    "residual_m_s": "m/s",
    "u_model_m_s": "m/s",
    "speed_model_m_s": "m/s",
    "alpha_model_rad": "rad",
    "in_fit": "",
    "in_held_out": "",
    "w_basestation_m_s": "m/s",
}


@dataclass(frozen=True)
class GliderFit:
    """A finished glider flight-model fit, as ``sepiida ident glider`` reports it.

    - ``parameters``: every parameter of the model, by name, in the model's order.
    - ``correlation`` / ``covariance``: numpy matrices over the parameters named in
      ``estimated`` (free and not on a bound); None when JᵀJ is singular.
    - ``condition_number`` (of the column-scaled JᵀJ), ``max_abs_correlation``,
      ``most_correlated`` and ``verdict`` (``"WellConstrained"``, ``"Correlated"`` or
      ``"PoorlyConstrained"``; ``verdict_text`` in words): how well the data constrain them.
    - ``rms_fitted_m_s``, ``mean_fitted_m_s``, ``n_fitted``: the residual w (model −
      measured) on the fitted samples; with a split (``held_out``), the same on the held-out
      samples (None without).
    - ``series``: every sample, one numpy array per column (:data:`SERIES_UNITS`): the inputs,
      the measured and modelled vertical velocity, the residual, the modelled speed and angle
      of attack, and ``in_fit`` / ``in_held_out`` masks.
    """

    model: str
    family: str
    family_name: str
    rho0_kg_m3: float
    parameters: Dict[str, FittedParameter]
    estimated: List[str]
    correlation: Optional[np.ndarray]
    covariance: Optional[np.ndarray]
    condition_number: float
    max_abs_correlation: float
    most_correlated: Optional[Tuple[str, str]]
    verdict: str
    verdict_text: str
    rms_fitted_m_s: float
    mean_fitted_m_s: float
    n_fitted: int
    held_out: bool
    rms_held_out_m_s: Optional[float]
    mean_held_out_m_s: Optional[float]
    n_held_out: Optional[int]
    cut_time_s: Optional[float]
    sigma_m_s: float
    cost: float
    used_residuals: int
    degrees_of_freedom: int
    evaluations: int
    termination: str
    fit_seconds: float
    labels: List[str]
    dropped: List[int]
    series_names: List[str]
    series: Dict[str, np.ndarray]

    def __getitem__(self, name: str) -> FittedParameter:
        """A parameter by its name (``cd0``, ``mass_kg``, …)."""
        return self.parameters[name]

    def values(self) -> Dict[str, float]:
        """The fitted value of every parameter, by name."""
        return {n: p.value for n, p in self.parameters.items()}

    def to_pandas(self) -> "pandas.DataFrame":
        """:attr:`series` as a pandas DataFrame (units in ``frame.attrs["units"]``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("GliderFit.to_pandas needs pandas: pip install pandas") from e
        frame = pd.DataFrame(self.series, copy=False)
        frame.attrs["units"] = {c: SERIES_UNITS[c] for c in self.series}
        frame.attrs["model"] = self.model
        return frame

    def __repr__(self) -> str:
        free = ", ".join(
            f"{p.name}={p.value:.6g}" + ("" if p.std_error is None else f"±{p.std_error:.2g}")
            for p in self.parameters.values()
            if p.free
        )
        return (
            f"GliderFit({self.model} {self.family}: {free}; RMS "
            f"{self.rms_fitted_m_s * 100:.4f} cm/s over {self.n_fitted} samples; {self.verdict})"
        )


def _is_path(x: Any) -> bool:
    return isinstance(x, (str, bytes, os.PathLike))


def _columns(data: Any, label: str) -> List[np.ndarray]:
    """The six flight columns of a dict, a DataFrame or a structured array, as float64."""
    out = []
    for col in FLIGHT_COLUMNS:
        try:
            raw = data[col]
        except (KeyError, IndexError, ValueError, TypeError):
            raise ValueError(
                f"series `{label}`: no column {col!r}; a flight series needs the columns "
                f"{', '.join(FLIGHT_COLUMNS)} (SI units)"
            ) from None
        try:
            values = np.ascontiguousarray(np.asarray(raw, dtype=np.float64))
        except (TypeError, ValueError) as e:
            raise ValueError(f"series `{label}`: column {col!r} is not numbers: {e}") from None
        if values.ndim != 1:
            raise ValueError(
                f"series `{label}`: column {col!r} has shape {values.shape}; one value per "
                "sample (1-D) is needed"
            )
        out.append(values)
    return out


def _series(data: Any, name: Optional[str]) -> List[Tuple[str, List[np.ndarray]]]:
    if isinstance(data, (list, tuple)):
        base = name or "data"
        return [(f"{base}[{k}]", _columns(d, f"{base}[{k}]")) for k, d in enumerate(data)]
    label = name or "data"
    return [(label, _columns(data, label))]


def _window(setting: str, w: Optional[Window]) -> Optional[Tuple[float, float]]:
    if w is None:
        return None
    try:
        lo, hi = w
    except (TypeError, ValueError):
        raise ValueError(
            f"{setting} = {w!r}: expected (min, max) in metres; None for an open side"
        ) from None
    return (-math.inf if lo is None else float(lo), math.inf if hi is None else float(hi))


def ident_glider(
    data: Any,
    *,
    family: Optional[str] = None,
    model: str = "steady",
    free: Optional[Sequence[str]] = None,
    fix: Optional[Mapping[str, float]] = None,
    start: Optional[Mapping[str, float]] = None,
    bounds: Optional[Mapping[str, Window]] = None,
    depth: Window = (5.0, None),
    score_depth: Optional[Window] = None,
    min_pitch_deg: float = 0.0,
    pump_guard_s: float = 0.0,
    split: Optional[float] = None,
    fit_half: Optional[str] = None,
    added_mass: Tuple[float, float] = (0.2, 0.92),
    momentum: bool = False,
    rho0: Optional[float] = None,
    cache: Optional[PathLike] = None,
    max_gap_s: float = 60.0,
    name: Optional[str] = None,
) -> GliderFit:
    """Fit a glider flight model to dives, as ``sepiida ident glider`` does.

    ``data`` is either what the command reads: a Slocum ``.dbd``/``.ebd`` file (its partner
    is found beside it) or Seaglider ``p*.nc`` file, or a list of them (fitted together); or
    your own samples: a dict of arrays, a pandas DataFrame or a structured numpy array with
    the columns of :data:`FLIGHT_COLUMNS` (SI units), or a list of those (dives fitted
    together). Arrays need ``family`` (``"slocum"`` or ``"seaglider"``); files decide it
    themselves (``family``, if given, must match). As from files, samples with a missing
    (NaN) field are dropped and a series is cut at gaps longer than ``max_gap_s``.

    The keywords are the command's options: ``model`` ``"steady"`` or ``"dynamic"``;
    ``free`` the free parameters (all others fixed; default Slocum cd0 and mass_kg,
    Seaglider hd_a, hd_b and volume_m3 from files, mass_kg, hd_a and hd_b from arrays);
    ``fix``/``start`` values by name; ``bounds`` ``{name: (lo, hi)}``; ``depth`` /
    ``score_depth`` windows in metres (None: open); ``min_pitch_deg``, ``pump_guard_s``;
    ``split`` and ``fit_half`` (``"first"``/``"second"``) for a held-out score;
    ``added_mass`` (k1, k2) and ``momentum`` for the dynamic model; ``rho0`` for dP/dt;
    ``cache`` the Slocum ``.cac`` folder. ``name`` labels array data in messages.

    Invalid input raises ValueError naming the setting, the series, the field and sample, and
    the allowed range; a missing or unreadable file OSError; a fit that fails RuntimeError.
    """
    files: Optional[List[str]] = None
    series = None
    if _is_path(data):
        files = [os.fsdecode(data)]
    elif isinstance(data, (list, tuple)) and data and all(_is_path(d) for d in data):
        files = [os.fsdecode(d) for d in data]
    else:
        series = _series(data, name)
    result = _ident_glider(
        files,
        series,
        family=family,
        model=model,
        free=None if free is None else [str(f) for f in free],
        fix=[(str(k), float(v)) for k, v in (fix or {}).items()],
        start=[(str(k), float(v)) for k, v in (start or {}).items()],
        bounds=[
            (str(k), *_window(f"bounds[{k!r}]", w))  # type: ignore[misc]
            for k, w in (bounds or {}).items()
        ],
        depth=_window("depth", depth),
        score_depth=_window("score_depth", score_depth),
        min_pitch_deg=float(min_pitch_deg),
        pump_guard_s=float(pump_guard_s),
        split=None if split is None else float(split),
        fit_half=fit_half,
        added_mass=(float(added_mass[0]), float(added_mass[1])),
        momentum=bool(momentum),
        rho0=None if rho0 is None else float(rho0),
        cache=None if cache is None else os.fspath(cache),
        max_gap_s=float(max_gap_s),
    )
    k = len(result["estimated"])

    def matrix(flat: Optional[np.ndarray]) -> Optional[np.ndarray]:
        return None if flat is None else flat.reshape(k, k)

    most = result["most_correlated"]
    return GliderFit(
        model=result["model"],
        family=result["family"],
        family_name=result["family_name"],
        rho0_kg_m3=result["rho0_kg_m3"],
        parameters={p["name"]: FittedParameter(**p) for p in result["parameters"]},
        estimated=list(result["estimated"]),
        correlation=matrix(result["correlation"]),
        covariance=matrix(result["covariance"]),
        condition_number=result["condition_number"],
        max_abs_correlation=result["max_abs_correlation"],
        most_correlated=None if most is None else (most[0], most[1]),
        verdict=result["verdict"],
        verdict_text=result["verdict_text"],
        rms_fitted_m_s=result["rms_fitted_m_s"],
        mean_fitted_m_s=result["mean_fitted_m_s"],
        n_fitted=result["n_fitted"],
        held_out=result["held_out"],
        rms_held_out_m_s=result["rms_held_out_m_s"],
        mean_held_out_m_s=result["mean_held_out_m_s"],
        n_held_out=result["n_held_out"],
        cut_time_s=result["cut_time_s"],
        sigma_m_s=result["sigma_m_s"],
        cost=result["cost"],
        used_residuals=result["used_residuals"],
        degrees_of_freedom=result["degrees_of_freedom"],
        evaluations=result["evaluations"],
        termination=result["termination"],
        fit_seconds=result["fit_seconds"],
        labels=list(result["labels"]),
        dropped=list(result["dropped"]),
        series_names=list(result["series_names"]),
        series=dict(result["series"]),
    )


def glider_predict(
    data: Any,
    *,
    family: str,
    parameters: Optional[Mapping[str, float]] = None,
    model: str = "steady",
    added_mass: Tuple[float, float] = (0.2, 0.92),
    momentum: bool = False,
    rho0: Optional[float] = None,
    name: Optional[str] = None,
) -> Dict[str, np.ndarray]:
    """The flight model the fit uses, run forward at given parameter values (no fit).

    ``data`` is one series (dict, DataFrame or structured array with :data:`FLIGHT_COLUMNS`);
    ``parameters`` overrides the values a fit would start from (the family's defaults, the
    Slocum volume 60/1024 m³). Returns ``w_measured_m_s`` (−dP/dt / (ρ0 g) of the given
    pressure), ``w_model_m_s``, ``u_model_m_s``, ``speed_model_m_s`` and
    ``alpha_model_rad``, one value per sample: what is needed to synthesise a dive with known
    parameters, or to look at a fit by hand.
    """
    label = name or "data"
    return dict(
        _predict_glider_w(
            (label, _columns(data, label)),
            family=family,
            parameters=[(str(k), float(v)) for k, v in (parameters or {}).items()],
            model=model,
            added_mass=(float(added_mass[0]), float(added_mass[1])),
            momentum=bool(momentum),
            rho0=None if rho0 is None else float(rho0),
        )
    )


@dataclass(frozen=True)
class VehicleParameter:
    """One of our vehicle's parameters after ``ident_vehicle`` (SI units).

    ``std_error`` is robust to correlated residuals (the one the CLI prints);
    ``std_error_independent`` what it would be were the residuals independent. ``unseen``:
    free, but the data do not move the model when it changes. ``display_unit`` and
    ``display_factor`` give the CLI's units (value × factor, e.g. cm).
    """

    name: str
    value: float
    std_error: Optional[float]
    std_error_independent: Optional[float]
    start: float
    file_value: float
    lower: float
    upper: float
    free: bool
    unseen: bool
    at_bound: bool
    display_unit: str
    display_factor: float


@dataclass(frozen=True)
class VehicleFit:
    """Our vehicle's characterisation fit, as ``sepiida ident vehicle`` reports it.

    ``parameters`` by name (``r_p3``, ``inertia``, …); ``initial`` each experiment's fitted
    initial pitch and rate; ``correlation`` over ``estimated`` (vehicle parameters and
    initial states, e.g. ``pitch0[1]``); the constraint numbers and ``verdict``;
    ``per_experiment`` what each experiment alone constrains (standard errors by parameter,
    RMS by channel); ``series`` one dict per experiment: ``time_s`` and, per fitted channel,
    ``<channel>_measured`` and ``<channel>_modelled`` arrays (SI: rad, rad/s, m).
    """

    parameters: Dict[str, VehicleParameter]
    initial: List[Dict[str, Any]]
    estimated: List[str]
    correlation: Optional[np.ndarray]
    condition_number: float
    max_abs_correlation: float
    most_correlated: Optional[Tuple[str, str]]
    verdict: str
    verdict_text: str
    evaluations: int
    termination: str
    sigma: float
    notes: List[str]
    per_experiment: List[Dict[str, Any]]
    series: List[Dict[str, Any]]

    def __getitem__(self, name: str) -> VehicleParameter:
        return self.parameters[name]

    def values(self) -> Dict[str, float]:
        """The fitted value of every parameter, by name (SI)."""
        return {n: p.value for n, p in self.parameters.items()}


def ident_vehicle(
    files: Union[PathLike, Sequence[PathLike]],
    *,
    vehicle: Optional[PathLike] = None,
    vehicle_toml: Optional[str] = None,
    free: Optional[Sequence[str]] = None,
    channels: Optional[Sequence[str]] = None,
    pitch_sigma_deg: float = 0.1,
    rate_sigma_deg_s: float = math.degrees(0.003),
    mass_sigma_cm: float = 0.03,
    step_s: float = 0.01,
) -> VehicleFit:
    """Fit our vehicle's pitch parameters to its characterisation routines, as ``sepiida
    ident vehicle`` does (same reader, same settings, same fit).

    ``files``: flight logs (``.mcap``, each unbroken run of MISSION cycles one experiment) or
    CSV files (columns ``t_s``, ``pwm``, ``pitch_deg`` and optionally ``pitch_rate_deg_s``,
    ``mass_position_cm``, ``bladder_command_cm3``, ``depth_m``). ``vehicle``: the vehicle file
    the software flew with (the built-in paper vehicle when omitted), or its text as
    ``vehicle_toml``. The keywords are the command's options. The fitted vehicle file that
    the command writes is not produced here: take the values from ``parameters``.
    """
    paths = [files] if _is_path(files) else list(files)  # type: ignore[list-item]
    r = _ident_vehicle(
        [os.fspath(p) for p in paths],
        vehicle=None if vehicle is None else os.fspath(vehicle),
        vehicle_toml=vehicle_toml,
        free=None if free is None else [str(f) for f in free],
        channels=None if channels is None else [str(c) for c in channels],
        pitch_sigma_deg=float(pitch_sigma_deg),
        rate_sigma_deg_s=float(rate_sigma_deg_s),
        mass_sigma_cm=float(mass_sigma_cm),
        step_s=float(step_s),
    )
    k = len(r["estimated"])
    corr = r["correlation"]
    most = r["most_correlated"]
    return VehicleFit(
        parameters={p["name"]: VehicleParameter(**p) for p in r["parameters"]},
        initial=list(r["initial"]),
        estimated=list(r["estimated"]),
        correlation=None if corr is None else corr.reshape(k, k),
        condition_number=r["condition_number"],
        max_abs_correlation=r["max_abs_correlation"],
        most_correlated=None if most is None else (most[0], most[1]),
        verdict=r["verdict"],
        verdict_text=r["verdict_text"],
        evaluations=r["evaluations"],
        termination=r["termination"],
        sigma=r["sigma"],
        notes=list(r["notes"]),
        per_experiment=list(r["per_experiment"]),
        series=list(r["series"]),
    )
