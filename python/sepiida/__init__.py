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

Inputs are read as the ``sepiida`` command line reads them: ``vehicle`` is a vehicle file
(the built-in paper vehicle when omitted), ``scenario`` a scenario file or a built-in
scenario name (the Fig. 15 staircase when omitted); ``vehicle_toml=``/``scenario_toml=``
take the TOML text itself. Invalid input raises ``ValueError`` with the file, the key and
the allowed range; an unreadable file ``OSError``; a run that fails ``RuntimeError``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Dict, Optional, Union

import numpy as np

from sepiida._sepiida import Glide, RunSummary, __version__, scenarios, trim
from sepiida._sepiida import simulate as _simulate

if TYPE_CHECKING:
    import pandas

__all__ = [
    "Glide",
    "Run",
    "RunSummary",
    "__version__",
    "scenarios",
    "simulate",
    "simulate_frame",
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
