"""ident_glider: the glider flight-model fit of `sepiida ident glider`, from Python.

- A dive synthesised by the library's own forward model (glider_predict) from known
  parameters, with white noise on the measured vertical velocity, fitted from arrays: the
  parameters come back within two standard errors (and exactly without noise).
- The real Slocum and Seaglider dives (SEPIIDA_GLIDER_DATA, as the Rust second-tier tests;
  these fail, not skip, without it): the numbers equal the CLI's parameters.csv, fit.csv
  and series.csv to the last digit, and the arrays of a file fit fitted again from Python
  give the same numbers.
- Bad input: ValueError (OSError for a missing file) naming the setting, the field, the
  sample and the allowed range.
"""

from __future__ import annotations

import csv
import importlib.util
import math
import os
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import sepiida
from conftest import run_cli

# ---- a synthetic dive -------------------------------------------------------------------

#: What the synthetic glider is: a Slocum with its default geometry, these two fitted.
TRUTH = {"cd0": 0.22, "mass_kg": 60.02}
RHO0_G = 1024.0 * 9.81  # the Slocum measurement convention: w = −dP/dt / (ρ0 g)


def density(z):
    return 1024.0 + 0.02 * np.clip(z, 0.0, 200.0)


def temperature(z):
    return 16.0 - 0.05 * np.clip(z, 0.0, 200.0)


def series_at(t, pitch, dv, z, pressure_z=None):
    # Held within −5..200 m: a trial leg overshoots before it is cut at its turning depth.
    pz = np.clip(z if pressure_z is None else pressure_z, -5.0, 200.0)
    return {
        "time_s": t,
        "pressure_pa": RHO0_G * pz,
        "pitch_rad": pitch,
        "buoyancy_change_m3": dv,
        "temperature_c": temperature(z),
        "density_kg_m3": density(z),
    }


def flown_depth(t, pitch, dv, z0):
    """The depth record the model itself flies from depth z0: the leapfrog whose central
    differences are the modelled w, iterated (Picard) because density, temperature and
    pressure depend on the depth, until no depth moves by more than 0.1 nm."""
    z = np.full_like(t, z0)
    for _ in range(300):
        w = sepiida.glider_predict(
            series_at(t, pitch, dv, z), family="slocum", parameters=TRUTH
        )["w_model_m_s"]
        new = np.empty_like(z)
        new[0] = z0
        new[1] = z0 - (t[1] - t[0]) * 0.5 * (w[0] + w[1])
        for i in range(1, len(t) - 1):
            new[i + 1] = new[i - 1] - (t[i + 1] - t[i - 1]) * w[i]
        moved = np.max(np.abs(new - z))
        z = new
        if moved < 1e-10:
            return z
    raise AssertionError(f"the synthetic depth did not settle (last change {moved} m)")


def synthetic_dive(noise_m_s: float, seed: int):
    """A yo between 3 m and 60 m flown by the model itself, 4 s samples: each leg holds its
    pitch (22°, 30°, 26°, 22°) and buoyancy ±200 cm³, reached through cosine ramps (20 s
    pitch, 40 s pump) from the last leg's, until the depth passes the leg's turning depth.
    The record starts and ends above 5 m, outside the fitted depth window, where the one-sided
    differences at its ends would not measure the model's w.

    Then white noise on the measured w: the pressure record changed so that its central
    differences carry it (density and temperature stay those of the flown depth)."""
    pitches = [22.0, 30.0, 26.0, 22.0]
    t: list = []
    pitch: list = []
    dv: list = []
    prev = (-pitches[0], -2e-4)
    ramp = lambda x: 0.5 - 0.5 * np.cos(np.pi * np.clip(x, 0.0, 1.0))  # noqa: E731
    for leg, p in enumerate(pitches):
        down = leg % 2 == 0
        sign = -1.0 if down else 1.0
        p_to, v_to = sign * p, sign * 2e-4
        start = len(t)
        t0 = t[-1] + 4.0 if t else 0.0
        for k in range(400):
            s = 4.0 * k
            t.append(t0 + s)
            pitch.append(np.radians(prev[0] + (p_to - prev[0]) * ramp(s / 20.0)))
            dv.append(prev[1] + (v_to - prev[1]) * ramp(s / 40.0))
        z = flown_depth(np.array(t), np.array(pitch), np.array(dv), 3.0)
        turn = next(
            i for i in range(start + 10, len(t)) if (z[i] > 60.0 if down else z[i] < 4.0)
        )
        del t[turn + 1 :], pitch[turn + 1 :], dv[turn + 1 :]
        prev = (np.degrees(pitch[-1]), dv[-1])
    t_, pitch_, dv_ = np.array(t), np.array(pitch), np.array(dv)
    z = flown_depth(t_, pitch_, dv_, 3.0)
    rng = np.random.default_rng(seed)
    dz = np.zeros_like(z)
    for i in range(1, len(t_) - 1):
        dz[i + 1] = dz[i - 1] - (t_[i + 1] - t_[i - 1]) * noise_m_s * rng.standard_normal()
    return series_at(t_, pitch_, dv_, z, pressure_z=z + dz), z


def test_the_synthetic_dive_is_flown_by_the_model():
    data, z = synthetic_dive(0.0, seed=1)
    assert z.min() > 2.0 and 60.0 < z.max() < 62.0, (z.min(), z.max())
    out = sepiida.glider_predict(data, family="slocum", parameters=TRUTH)
    # The measurement (central differences of the pressure) is the model's own w inside the
    # record; the two end samples use one-sided differences.
    inner = slice(1, -1)
    err = np.max(np.abs(out["w_measured_m_s"][inner] - out["w_model_m_s"][inner]))
    assert err < 1e-8, err
    # The ends, where they would not, lie outside the fitted depth window (5 m down).
    assert z[0] < 5.0 and z[-1] < 5.0
    # It glides: down and up at several cm/s.
    w = out["w_model_m_s"]
    assert w.min() < -0.1 and w.max() > 0.05, (w.min(), w.max())


def test_a_noise_free_dive_gives_back_its_parameters():
    data, _ = synthetic_dive(0.0, seed=1)
    fit = sepiida.ident_glider(data, family="slocum", free=["cd0", "mass"])
    for name, truth in TRUTH.items():
        assert fit[name].value == pytest.approx(truth, rel=1e-5), name
    assert fit.rms_fitted_m_s < 1e-4


def test_round_trip_recovers_the_parameters_within_two_standard_errors():
    """20 dives, each with its own noise: every fit lands within two of its standard errors
    of the truth as often as a calibrated σ says (95 %: here at least 17 of 20 for each
    parameter), and the errors in units of σ have mean ≈ 0 and spread ≈ 1, so the standard
    errors are neither optimistic nor pessimistic."""
    noise = 0.005
    z_scores = {name: [] for name in TRUTH}
    for seed in range(20):
        data, _ = synthetic_dive(noise, seed=seed)
        fit = sepiida.ident_glider(data, family="slocum", free=["cd0", "mass"])
        assert fit.termination == "converged"
        for name, truth in TRUTH.items():
            p = fit[name]
            assert p.status == "free" and p.std_error is not None
            assert p.std_error < 0.02 * abs(truth), (name, p)
            z_scores[name].append((p.value - truth) / p.std_error)
    for name, z in z_scores.items():
        z = np.array(z)
        assert np.sum(np.abs(z) < 2.0) >= 17, (name, z)
        assert abs(z.mean()) < 0.6 and 0.6 < z.std() < 1.6, (name, z.mean(), z.std())

def test_a_fit_reports_parameters_correlation_statistics_and_series():
    noise = 0.005
    data, _ = synthetic_dive(noise, seed=0)
    fit = sepiida.ident_glider(data, family="slocum", free=["cd0", "mass"])
    # The residual is the noise put in.
    assert fit.rms_fitted_m_s == pytest.approx(noise, rel=0.1)
    in_window = data["pressure_pa"] / 1e4 >= 5.0  # the default depth window, 5 m down
    assert fit.n_fitted == in_window.sum() > 400
    assert fit.estimated == ["mass_kg", "cd0"]
    assert fit.correlation.shape == (2, 2)
    np.testing.assert_allclose(np.diag(fit.correlation), 1.0)
    assert fit.max_abs_correlation == pytest.approx(abs(fit.correlation[0, 1]))
    assert fit.verdict in ("WellConstrained", "Correlated")
    assert fit["ah"].status == "fixed" and fit["ah"].std_error is None
    # The modelled and measured series, as arrays and as a DataFrame.
    s = fit.series
    np.testing.assert_array_equal(s["residual_m_s"], s["w_model_m_s"] - s["w_measured_m_s"])
    assert s["in_fit"].dtype == np.bool_
    np.testing.assert_array_equal(s["in_fit"], in_window)
    frame = fit.to_pandas()
    assert len(frame) == len(data["time_s"])
    assert frame.attrs["units"]["w_model_m_s"] == "m/s"


def test_a_dataframe_and_a_dict_give_the_same_fit():
    pd = pytest.importorskip("pandas")
    data, _ = synthetic_dive(0.005, seed=3)
    frame = pd.DataFrame(data)
    frame["extra"] = 1.0  # other columns are left alone
    a = sepiida.ident_glider(data, family="slocum", model="steady")
    b = sepiida.ident_glider(frame, family="slocum", model="steady")
    assert a.values() == b.values()
    assert a.rms_fitted_m_s == b.rms_fitted_m_s


def test_missing_samples_are_dropped_as_from_files():
    data, _ = synthetic_dive(0.005, seed=3)
    holed = {k: v.copy() for k, v in data.items()}
    holed["temperature_c"][[10, 11, 200]] = np.nan
    fit = sepiida.ident_glider(holed, family="slocum")
    assert fit.dropped == [3]
    assert len(fit.series["time_s"]) == len(data["time_s"]) - 3


def test_the_gil_is_released_while_the_fit_runs():
    # As for simulate: a fit in a thread while this thread keeps taking timestamps; were the
    # GIL held, one gap would be as long as the fit.
    data, _ = synthetic_dive(0.005, seed=5)
    kw = dict(family="slocum", model="dynamic", free=["cd0", "mass", "compress"])
    start = time.perf_counter()
    sepiida.ident_glider(data, **kw)
    one_fit = time.perf_counter() - start

    def worker():
        for _ in range(2):
            sepiida.ident_glider(data, **kw)

    t = threading.Thread(target=worker)
    stamps = []
    t.start()
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    assert len(stamps) > 100
    gaps = np.diff(stamps)
    assert gaps.max() < 0.5 * one_fit, (
        f"the main thread stalled {gaps.max():.3f} s during fits of {one_fit:.3f} s each"
    )


# ---- bad input ------------------------------------------------------------------------------


def small():
    data, _ = synthetic_dive(0.005, seed=3)
    return data


@pytest.mark.parametrize(
    "kwargs, needles",
    [
        ({"free": ["wings"]}, ['`free` = "wings" is not allowed: one of', '"cd0"', '"mass_kg"']),
        ({"free": ["hd_a"]}, ['`free` = "hd_a" is not allowed', "the parameters of the Slocum"]),
        ({"fix": {"cd0": 0.1}, "free": ["cd0"]}, ["`free`", "at least one parameter that is not also fixed"]),
        ({"min_pitch_deg": 120}, ["`min_pitch_deg` = 120 is not allowed: [0, 90] deg"]),
        ({"split": 1.5}, ["`split` = 1.5 is not allowed: (0, 1)"]),
        ({"depth": (30, 10)}, ["`depth` = 30..10 is not allowed: MIN..MAX with MIN < MAX, in m"]),
        ({"rho0": 2000}, ["`rho0` = 2000 is not allowed: [900, 1100] kg/m³"]),
        ({"model": "wiggly"}, ["model", "wiggly", "steady", "dynamic"]),
        ({"fit_half": "middle"}, ["fit_half", "first", "second"]),
        ({"family": "torpedo"}, ["family", "torpedo", "slocum", "seaglider"]),
        ({"family": None}, ["family", "needed with arrays"]),
        ({"bounds": {"cd0": (1.0, 0.5)}}, ["cd0", "lower < upper"]),
        ({"start": {"cd0": 9.0}}, ["cd0", "outside its bounds"]),
        ({"added_mass": (-1.0, 0.92)}, ["added_mass_axial"]),
        ({"depth": (200, None)}, ["no sample is selected", "depth"]),
    ],
)
def test_bad_settings_name_the_setting_and_the_allowed_values(kwargs, needles):
    args = {"family": "slocum", **kwargs}
    with pytest.raises(ValueError) as e:
        sepiida.ident_glider(small(), **args)
    for n in needles:
        assert n in str(e.value), (kwargs, str(e.value))


def test_bad_data_names_the_series_the_field_and_the_sample():
    data = small()
    n = len(data["time_s"])
    cases = [
        ("pitch_rad", lambda v: np.degrees(v), ["pitch_rad[0]", "[-1.6, 1.6]", "`dive`"]),
        ("density_kg_m3", lambda v: v - 1000.0, ["density_kg_m3[0]", "[900, 1100]"]),
        ("time_s", lambda v: np.r_[v[:5], v[3:]], ["time_s has", "samples"]),
        ("pressure_pa", lambda v: v[:-1], [f"pressure_pa has {n - 1} samples, time_s has {n}"]),
    ]
    for field, change, needles in cases:
        bad = dict(data)
        bad[field] = change(data[field])
        with pytest.raises(ValueError) as e:
            sepiida.ident_glider(bad, family="slocum", name="dive")
        for n in needles:
            assert n in str(e.value), (field, str(e.value))
    bad = dict(data)
    bad["time_s"] = data["time_s"].copy()
    bad["time_s"][7] = bad["time_s"][6]
    with pytest.raises(ValueError, match=r"time_s must increase strictly: sample 7"):
        sepiida.ident_glider(bad, family="slocum")
    del bad["temperature_c"]
    with pytest.raises(ValueError, match="no column 'temperature_c'"):
        sepiida.ident_glider(bad, family="slocum")
    bad = dict(data)
    bad["pitch_rad"] = ["level"] * len(data["time_s"])
    with pytest.raises(ValueError, match="column 'pitch_rad' is not numbers"):
        sepiida.ident_glider(bad, family="slocum")
    bad = {k: np.full(len(data["time_s"]), np.nan) for k in data}
    with pytest.raises(ValueError, match="no usable samples"):
        sepiida.ident_glider(bad, family="slocum")


def test_bad_files_are_named(tmp_path):
    notes = tmp_path / "notes.txt"
    notes.write_text("hello")
    with pytest.raises(ValueError, match=r"notes\.txt.*\.dbd"):
        sepiida.ident_glider(notes)
    lone = tmp_path / "unit-2020-001-0-0.dbd"
    lone.write_text("not really")
    with pytest.raises(OSError, match=r"unit-2020-001-0-0\.ebd.*science-computer"):
        sepiida.ident_glider(lone)
    (tmp_path / "unit-2020-001-0-0.ebd").write_text("dbd_label: nonsense\n")
    lone.write_text("dbd_label: nonsense\n")
    with pytest.raises(ValueError, match="unit-2020-001-0-0"):
        sepiida.ident_glider(str(lone))
    with pytest.raises(ValueError, match="but the files are Slocum files"):
        sepiida.ident_glider(lone, family="seaglider")
    with pytest.raises(ValueError, match=r"`min_pitch_deg` = 120 is not allowed: \[0, 90\] deg"):
        # Settings are checked before a file is read.
        sepiida.ident_glider(lone, min_pitch_deg=120)


# ---- the real dives, against the CLI --------------------------------------------------------


@pytest.fixture(scope="session")
def glider_data() -> Path:
    given = os.environ.get("SEPIIDA_GLIDER_DATA")
    if not given:
        pytest.fail(
            "SEPIIDA_GLIDER_DATA is not set: run `export SEPIIDA_GLIDER_DATA=$(.ci/fetch-glider-data)` first"
        )
    d = Path(given)
    for sub in ("slocum/sebastian-2014-204-05-000.dbd", "seaglider/sg271/p2710003.nc"):
        if not (d / sub).exists():
            pytest.fail(f"SEPIIDA_GLIDER_DATA={d} lacks {sub}: rerun .ci/fetch-glider-data")
    return d


def read_rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as f:
        return list(csv.reader(f))


def cli_fit(cli, files, args, out: Path):
    run_cli(cli, "ident", "glider", *map(str, files), *args, "--out", str(out), "--no-plots")
    rows = read_rows(out / "parameters.csv")
    params = {r[0]: dict(zip(rows[0], r)) for r in rows[1:]}
    keys = {k: v for k, v in read_rows(out / "fit.csv")[1:]}
    series = read_rows(out / "series.csv")
    columns = {h: np.array([float(r[i]) for r in series[1:]]) for i, h in enumerate(series[0])}
    return params, keys, columns


def opt(v: str):
    # float() of the CLI's shortest round-trip text is the exact f64 it printed.
    return None if v == "" else float(v)


def assert_same_as_cli(fit, params, keys, columns):
    assert list(fit.parameters) == list(params)
    for name, p in fit.parameters.items():
        row = params[name]
        assert p.value == float(row["value"]), name
        assert p.std_error == opt(row["std_error"]), name
        assert p.status == row["status"], name
        assert (p.lower, p.upper, p.start) == (
            float(row["lower"]),
            float(row["upper"]),
            float(row["start"]),
        ), name
        assert p.basestation == opt(row["basestation"]), name
    assert fit.model == keys["model"]
    assert fit.evaluations == int(keys["evaluations"])
    assert fit.condition_number == float(keys["condition_number"])
    assert fit.max_abs_correlation == float(keys["max_abs_correlation"])
    assert fit.verdict == keys["verdict"]
    assert fit.rms_fitted_m_s * 100.0 == float(keys["rms_fitted_cm_s"])
    assert fit.mean_fitted_m_s * 100.0 == float(keys["mean_fitted_cm_s"])
    assert fit.n_fitted == int(keys["n_fitted"])
    if fit.held_out:
        assert fit.rms_held_out_m_s * 100.0 == float(keys["rms_held_out_cm_s"])
        assert fit.n_held_out == int(keys["n_held_out"])
    else:
        assert "rms_held_out_cm_s" not in keys
    s = fit.series
    np.testing.assert_array_equal(s["time_s"], columns["time_s"])
    np.testing.assert_array_equal(s["w_measured_m_s"] * 100.0, columns["w_measured_cm_s"])
    np.testing.assert_array_equal(s["w_model_m_s"] * 100.0, columns["w_model_cm_s"])
    np.testing.assert_array_equal(s["speed_model_m_s"] * 100.0, columns["speed_model_cm_s"])
    np.testing.assert_array_equal(s["in_fit"].astype(float), columns["in_fit"])
    np.testing.assert_array_equal(s["series"].astype(float), columns["series"])


#: gliderflight's reference workflow, as the Rust second-tier test runs it.
GLIDERFLIGHT = dict(
    depth=(10, 30),
    free=["cd0", "mass"],
    fix={"ah": 3.8, "cd1": 10.5, "volume": 0.05859375},
    model="steady",
)
GLIDERFLIGHT_CLI = [
    "--depth", "10..30", "--free", "cd0,mass", "--fix", "ah=3.8,cd1=10.5,volume=0.05859375",
    "--model", "steady",
]


def test_slocum_fit_equals_the_cli_to_the_last_digit(cli, glider_data, tmp_path):
    dive = glider_data / "slocum" / "sebastian-2014-204-05-000.dbd"
    fit = sepiida.ident_glider(dive, **GLIDERFLIGHT, split=0.5)
    assert_same_as_cli(fit, *cli_fit(cli, [dive], [*GLIDERFLIGHT_CLI, "--split", "0.5"], tmp_path))
    # The Rust test's reference numbers (gliderflight 1.2.1's optimum on the first half).
    assert fit.n_held_out == 504
    assert abs(fit.rms_held_out_m_s * 100 - 1.001) < 0.02


def test_slocum_dynamic_fit_equals_the_cli(cli, glider_data, tmp_path):
    dive = glider_data / "slocum" / "sebastian-2014-204-05-000.dbd"
    kw = dict(GLIDERFLIGHT, model="dynamic", added_mass=(0.2, 0.98))
    fit = sepiida.ident_glider(dive, **kw)
    args = [*GLIDERFLIGHT_CLI[:-2], "--model", "dynamic", "--added-mass", "0.2,0.98"]
    assert_same_as_cli(fit, *cli_fit(cli, [dive], args, tmp_path))
    assert abs(fit["cd0"].value - 0.1412) < 0.002


def test_seaglider_fit_equals_the_cli(cli, glider_data, tmp_path):
    sg = glider_data / "seaglider" / "sg271"
    files = [sg / f"p271000{k}.nc" for k in (1, 2, 3)]
    fit = sepiida.ident_glider(files)
    assert_same_as_cli(fit, *cli_fit(cli, files, [], tmp_path))
    assert fit.family == "seaglider"
    assert fit["hd_a"].basestation == pytest.approx(0.001584893, abs=1e-8)
    assert "w_basestation_m_s" in fit.series


def test_arrays_of_a_file_fit_give_the_file_fit(glider_data):
    """The same samples handed over as arrays (one dict per series, as the files were cut)
    are fitted to the same numbers: the array path is the file path."""
    dive = glider_data / "slocum" / "sebastian-2014-204-05-000.dbd"
    from_files = sepiida.ident_glider(dive, **GLIDERFLIGHT)
    s = from_files.series
    pieces = [
        {c: s[c][s["series"] == k] for c in sepiida.FLIGHT_COLUMNS}
        for k in range(len(from_files.series_names))
    ]
    from_arrays = sepiida.ident_glider(pieces, family="slocum", **GLIDERFLIGHT)
    assert from_arrays.values() == from_files.values()
    assert [p.std_error for p in from_arrays.parameters.values()] == [
        p.std_error for p in from_files.parameters.values()
    ]
    assert from_arrays.rms_fitted_m_s == from_files.rms_fitted_m_s
    assert math.isfinite(from_files.condition_number)


def test_the_worked_example_runs_and_its_richer_model_scores_better(glider_data, capsys):
    path = Path(__file__).resolve().parents[1] / "examples" / "ident_glider.py"
    spec = importlib.util.spec_from_file_location("ident_glider_example", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    dive = glider_data / "slocum" / "sebastian-2014-204-05-000.dbd"
    steady, dynamic = example.main([str(dive)])
    out = capsys.readouterr().out
    assert "from the files: steady model" in out and "from a DataFrame: dynamic model" in out
    assert dynamic.n_held_out == steady.n_held_out == 504
    assert dynamic.rms_held_out_m_s < steady.rms_held_out_m_s
    assert dynamic["compress_per_pa"].status == "free"
