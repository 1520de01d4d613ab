"""ident_vehicle: `sepiida ident vehicle` from Python.

The CLI flies the identification routine in SITL on a plant that is not what the vehicle
file says (as the Rust test of the command does); the same log fitted from Python gives the
command's modelled series to the last digit, and the flown parameters back. Bad input is a
ValueError (OSError for a missing file) naming the file, the line and the column.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import sepiida
from conftest import run_cli

#: The identifiable values of the paper vehicle changed by 4–75 %: the plant SITL flies.
PLANT_EDITS = [
    ("z_offset_cm = 2.32", "z_offset_cm = 2.6"),
    ("j_f2_kg_m2 = 14.2225", "j_f2_kg_m2 = 12.0"),
    ("k_omega1 = -1.6", "k_omega1 = -2.2"),
    ("k_omega2 = 0.0 ", "k_omega2 = -4.0 "),
    ("max_speed_cm_s = 1.0 ", "max_speed_cm_s = 0.8 "),
    ("time_constant_s = 0.2 ", "time_constant_s = 0.35 "),
    ("pwm_max = 22.0", "pwm_max = 21.0"),
    ("end_stop_cm = 10.16", "end_stop_cm = 9.0"),
]

@pytest.fixture(scope="module")
def flight(cli, repo, tmp_path_factory):
    d = tmp_path_factory.mktemp("ident-vehicle")
    text = (repo / "vehicles" / "sepiida.toml").read_text()
    plant = text
    for old, new in PLANT_EDITS:
        assert old in plant, f"vehicles/sepiida.toml no longer has {old!r}"
        plant = plant.replace(old, new, 1)
    (d / "sepiida.toml").write_text(text)
    (d / "plant.toml").write_text(plant)
    run_cli(
        cli, "sitl", str(repo / "missions" / "ident-vehicle.toml"),
        "--vehicle", str(d / "sepiida.toml"), "--plant", str(d / "plant.toml"),
        "--param", "PIT_LIMIT=89", "--param", "STALL_TOL=0.02",
        "--no-plots", "--out", str(d / "flight"),
    )
    return d


def read_columns(path: Path) -> dict:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    return {h: np.array([float(r[i]) for r in rows[1:]]) for i, h in enumerate(rows[0])}


def test_a_log_fitted_from_python_is_the_clis_fit(cli, flight):
    log = flight / "flight" / "flight.mcap"
    vehicle = flight / "sepiida.toml"
    fit = sepiida.ident_vehicle(log, vehicle=vehicle)
    run_cli(cli, "ident", "vehicle", str(log), "--vehicle", str(vehicle), "--no-plots",
            "--out", str(flight / "fit"))
    cli_series = read_columns(flight / "fit" / "fit-1-flight_mcap.csv")
    assert len(fit.series) == 1
    s = fit.series[0]
    np.testing.assert_array_equal(s["time_s"], cli_series["time_s"])
    # The CLI writes degrees and centimetres: the same products of the same numbers.
    deg = 180.0 / math.pi
    for channel, f, unit in [("pitch", deg, "deg"), ("mass_position", 100.0, "cm")]:
        for what in ("measured", "modelled"):
            np.testing.assert_array_equal(
                s[f"{channel}_{what}"] * f, cli_series[f"{channel}_{what}_{unit}"],
                err_msg=f"{channel}_{what}",
            )
    # The summary's table: each fitted value ± σ as the CLI prints it (6 decimals in its
    # display unit; Rust writes the exponent without padding).
    summary = (flight / "fit" / "summary.txt").read_text()
    for name, p in fit.parameters.items():
        if not p.free or p.std_error is None:
            continue
        mantissa, exponent = f"{p.std_error * p.display_factor:.2e}".split("e")
        printed = f"{p.value * p.display_factor:.6f} ± {mantissa}e{int(exponent)} {p.display_unit}"
        line = next(l for l in summary.splitlines() if l.startswith(f"{name} "))
        assert printed in line, (printed, line)
    assert f"verdict: {fit.verdict_text}" in summary
    assert fit.verdict in ("WellConstrained", "Correlated", "PoorlyConstrained")
    assert fit.correlation.shape == (len(fit.estimated),) * 2
    np.testing.assert_allclose(np.diag(fit.correlation), 1.0)
    assert fit.per_experiment[0]["experiment"] == "flight.mcap"
    assert set(fit.per_experiment[0]["rms"]) == {"pitch", "mass_position"}


def test_bad_vehicle_input_is_named(tmp_path):
    rows = "".join(f"{i * 0.02},11,0.5\n" for i in range(20))
    bad = tmp_path / "bad-number.csv"
    bad.write_text(f"t_s,pwm,pitch_deg\n0,11,0\n0.02,eleven,0\n{rows}")
    with pytest.raises(ValueError) as e:
        sepiida.ident_vehicle(bad)
    assert "bad-number.csv" in str(e.value) and "line 3, column `pwm`" in str(e.value)
    typo = tmp_path / "typo.csv"
    typo.write_text(f"t_s,pwm,pitch_dge\n{rows}")
    with pytest.raises(ValueError, match="unknown column `pitch_dge`"):
        sepiida.ident_vehicle([typo])
    good = tmp_path / "good.csv"
    good.write_text(f"t_s,pwm,pitch_deg\n{rows}")
    with pytest.raises(ValueError, match="good.csv: given twice"):
        sepiida.ident_vehicle([good, good])
    with pytest.raises(OSError, match="nope.csv: cannot read the file"):
        sepiida.ident_vehicle(tmp_path / "nope.csv")
    with pytest.raises(ValueError, match=r'`free` = "wings" is not allowed: one of "r_p3"'):
        sepiida.ident_vehicle(good, free=["wings"])
    with pytest.raises(ValueError, match=r"`step_s` = 0.5 is not allowed: \(0, 0.1\] s"):
        sepiida.ident_vehicle(good, step_s=0.5)
    with pytest.raises(ValueError, match=r'`channels` = "roll" is not allowed: one of'):
        sepiida.ident_vehicle(good, channels=["roll"])
