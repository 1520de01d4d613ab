"""Sepiida: the underwater-glider simulator of the Sepiida project, from Python.

The work is done in Rust (the ``sepiida._sepiida`` extension) with the GIL released, so
threads, ``concurrent.futures`` and Dask workers run calls side by side.

>>> import sepiida
>>> glide = sepiida.trim(-30.0, 0.3)
>>> glide.flyable
True
>>> run = sepiida.simulate("fig15-pwm-staircase")
>>> run["time_s"][-1]
200.0

``ident_glider`` fits a glider flight model to Slocum or Seaglider dives (the files
``sepiida ident glider`` reads, or your own arrays), as the command does; ``ident_vehicle``
fits our vehicle's pitch parameters to its flight logs or CSV files, as ``sepiida ident
vehicle`` does.

Inputs are read as the ``sepiida`` command line reads them: ``vehicle`` is a vehicle file
(the built-in paper vehicle when omitted), ``scenario`` a scenario file or a built-in
scenario name (the Fig. 15 staircase when omitted); ``vehicle_toml=``/``scenario_toml=``
take the TOML text itself. Invalid input raises ``ValueError`` with the file, the key and
the allowed range; an unreadable file ``OSError``; a run that fails ``RuntimeError``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from sepiida._sepiida import Glide, RunSummary, __version__, scenarios, shard_ranges, trim
from sepiida._sepiida import merge_sweep as _merge_sweep
from sepiida._sepiida import read_sweep as _read_sweep
from sepiida._sepiida import simulate as _simulate
from sepiida._sepiida import sweep as _sweep
from sepiida._ident import (
    FLIGHT_COLUMNS,
    SERIES_UNITS,
    FittedParameter,
    GliderFit,
    VehicleFit,
    VehicleParameter,
    glider_predict,
    ident_glider,
    ident_vehicle,
)

if TYPE_CHECKING:
    import pandas

__all__ = [
    "FLIGHT_COLUMNS",
    "FittedParameter",
    "Glide",
    "GliderFit",
    "Run",
    "RunSummary",
    "SERIES_UNITS",
    "SweepResult",
    "VehicleFit",
    "VehicleParameter",
    "__version__",
    "glider_predict",
    "ident_glider",
    "ident_vehicle",
    "merge_sweep",
    "read_sweep",
    "scenarios",
    "shard_ranges",
    "simulate",
    "simulate_frame",
    "sweep",
    "trim",
]

PathLike = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class Run:
    """A finished simulation: the time series column by column, and the summary.

    ``columns`` maps each ``timeseries.csv`` header (``time_s``, ``depth_m``,
    ``pitch_deg``, …) to a float64 array with one value per sample; ``units`` maps the same
    headers to their units (``s``, ``m``, ``deg``, …).
    """

    columns: Dict[str, np.ndarray]
    units: Dict[str, str]
    summary: RunSummary

    def __getitem__(self, header: str) -> np.ndarray:
        return self.columns[header]

    def __len__(self) -> int:
        """The number of samples."""
        return len(self.columns["time_s"])

    def final(self) -> Dict[str, float]:
        """The last sample (the end of the scenario or the stop event), by header."""
        return {h: float(v[-1]) for h, v in self.columns.items()}

    def to_pandas(self) -> "pandas.DataFrame":
        """The time series as a pandas DataFrame, one column per header, indexed by sample.

        Needs pandas (``pip install pandas``); ImportError says so when it is missing.
        """
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Run.to_pandas needs pandas: pip install pandas") from e
        frame = pd.DataFrame(self.columns, copy=False)
        frame.attrs["units"] = dict(self.units)
        frame.attrs["scenario"] = self.summary.scenario
        frame.attrs["vehicle"] = self.summary.vehicle
        return frame


def simulate(
    scenario: Optional[PathLike] = None,
    vehicle: Optional[PathLike] = None,
    *,
    scenario_toml: Optional[str] = None,
    vehicle_toml: Optional[str] = None,
) -> Run:
    """Run a scenario on a vehicle, as ``sepiida simulate`` does, without writing files.

    Returns a :class:`Run` whose columns equal ``timeseries.csv``'s, value for value.
    """
    columns, units, summary = _simulate(
        None if scenario is None else os.fspath(scenario),
        None if vehicle is None else os.fspath(vehicle),
        scenario_toml=scenario_toml,
        vehicle_toml=vehicle_toml,
    )
    return Run(columns=columns, units=units, summary=summary)


def simulate_frame(
    scenario: Optional[PathLike] = None,
    vehicle: Optional[PathLike] = None,
    *,
    scenario_toml: Optional[str] = None,
    vehicle_toml: Optional[str] = None,
) -> "pandas.DataFrame":
    """:func:`simulate`, returned as a pandas DataFrame (units in ``frame.attrs["units"]``)."""
    return simulate(
        scenario, vehicle, scenario_toml=scenario_toml, vehicle_toml=vehicle_toml
    ).to_pandas()


Column = Union[np.ndarray, List[Optional[str]]]


def _fspath(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


@dataclass(frozen=True)
class SweepResult:
    """Rows of a sweep (or of one shard), column by column, one row per member.

    The columns are those of the Parquet file ``sepiida sweep`` writes, in its order:
    ``member``, ``seed``, ``error``, ``invalid_input``, ``end``, ``end_time_s``, ``abort_cause``,
    ``abort_time_s``, ``max_depth_m``, ``time_outside_envelope_s``, then each varied
    parameter by its key, then each metric by its name. Numbers are numpy arrays (``member``
    and ``seed`` uint64, the rest float64, NaN where the file has no value); ``error``,
    ``end`` and ``abort_cause`` are lists of str or None. A failed member has its message in
    ``error`` and NaN metrics; it never stops the sweep. ``invalid_input`` (a list of bool or
    None) says whether that member's input was refused (its values make an invalid vehicle,
    scenario, mission or parameter) rather than its run failing.
    """

    columns: Dict[str, Column]
    name: str
    members: int
    parameters: List[str]
    metrics: List[str]
    spec_text: str

    def __getitem__(self, column: str) -> Column:
        return self.columns[column]

    def __len__(self) -> int:
        """The number of rows (members run)."""
        return len(self.columns["member"])

    def failed(self) -> List[Tuple[int, str]]:
        """(member, error) of each member that failed."""
        return [
            (int(m), e)
            for m, e in zip(self.columns["member"], self.columns["error"])
            if e is not None
        ]

    def equals(self, other: "SweepResult") -> bool:
        """Same spec and the same rows, bit for bit (NaN equal to NaN)."""
        if self.spec_text != other.spec_text or list(self.columns) != list(other.columns):
            return False
        for name, a in self.columns.items():
            b = other.columns[name]
            if isinstance(a, np.ndarray):
                if a.dtype != b.dtype or a.shape != b.shape:
                    return False
                if a.dtype.kind == "f":
                    # Bit patterns: NaN equals NaN, 0.0 differs from -0.0.
                    if not np.array_equal(a.view(np.uint64), b.view(np.uint64)):
                        return False
                elif not np.array_equal(a, b):
                    return False
            elif list(a) != list(b):
                return False
        return True

    @staticmethod
    def concat(parts: Iterable["SweepResult"]) -> "SweepResult":
        """Join shards of one spec into one result in member order. Raises ValueError when
        they come from different specs, overlap, or leave members out."""
        parts = list(parts)
        if not parts:
            raise ValueError("SweepResult.concat: no parts")
        first = parts[0]
        for p in parts[1:]:
            if p.spec_text != first.spec_text:
                raise ValueError(
                    f"SweepResult.concat: sweep {p.name!r} comes from a different spec "
                    f"than sweep {first.name!r}"
                )
        member = np.concatenate([p.columns["member"] for p in parts])
        order = np.argsort(member, kind="stable")
        expected = np.arange(first.members, dtype=np.uint64)
        if not np.array_equal(member[order], expected):
            raise ValueError(
                f"SweepResult.concat: the parts hold {len(member)} rows, not members "
                f"0..{first.members - 1} once each"
            )
        columns: Dict[str, Column] = {}
        for name, col in first.columns.items():
            if isinstance(col, np.ndarray):
                columns[name] = np.concatenate([p.columns[name] for p in parts])[order]
            else:
                joined = [v for p in parts for v in p.columns[name]]
                columns[name] = [joined[i] for i in order]
        return SweepResult(
            columns=columns,
            name=first.name,
            members=first.members,
            parameters=list(first.parameters),
            metrics=list(first.metrics),
            spec_text=first.spec_text,
        )

    def to_pandas(self) -> "pandas.DataFrame":
        """The rows as a pandas DataFrame, one column per column. Needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("SweepResult.to_pandas needs pandas: pip install pandas") from e
        frame = pd.DataFrame(self.columns)
        frame.attrs["sweep"] = self.name
        return frame


def _result(columns: Dict[str, Column], info: dict) -> SweepResult:
    return SweepResult(
        columns=columns,
        name=info["name"],
        members=info["members"],
        parameters=info["parameters"],
        metrics=info["metrics"],
        spec_text=info["text"],
    )


def sweep(
    spec: Optional[PathLike] = None,
    *,
    spec_toml: Optional[str] = None,
    base_dir: Optional[PathLike] = None,
    shard: Optional[Tuple[int, int]] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
) -> SweepResult:
    """Run a sweep spec (``sepiida sweep SPEC.toml``) in this process and return its rows.

    ``spec`` is the spec file; or ``spec_toml`` its text, with relative paths in it resolved
    against ``base_dir`` (default: the working directory). ``shard=(i, n)`` runs the
    deterministic slice ``--shard i/n`` runs; ``threads`` threads (default one per core)
    share the members, and the rows are the same whatever their number. With ``out``, the
    rows are also written to that Parquet file, byte for byte what ``sepiida sweep`` writes.
    """
    columns, info = _sweep(
        _fspath(spec),
        spec_toml=spec_toml,
        base_dir=_fspath(base_dir),
        shard=None if shard is None else (int(shard[0]), int(shard[1])),
        threads=threads,
        out=_fspath(out),
    )
    return _result(columns, info)


def read_sweep(
    path: PathLike,
    spec: Optional[PathLike] = None,
    *,
    spec_toml: Optional[str] = None,
    base_dir: Optional[PathLike] = None,
) -> SweepResult:
    """Read a results file (a whole sweep or a shard) of ``spec`` back as a SweepResult."""
    columns, info = _read_sweep(
        os.fspath(path), _fspath(spec), spec_toml=spec_toml, base_dir=_fspath(base_dir)
    )
    return _result(columns, info)


def merge_sweep(
    inputs: Sequence[PathLike],
    out: PathLike,
    spec: Optional[PathLike] = None,
    *,
    spec_toml: Optional[str] = None,
    base_dir: Optional[PathLike] = None,
) -> int:
    """Join shard files of one spec into ``out`` (``sepiida sweep merge``): the same bytes
    as one run of the whole sweep. Returns the number of members."""
    return _merge_sweep(
        [os.fspath(p) for p in inputs],
        os.fspath(out),
        _fspath(spec),
        spec_toml=spec_toml,
        base_dir=_fspath(base_dir),
    )
