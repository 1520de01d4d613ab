"""simulate: the same numbers as `sepiida simulate`'s timeseries.csv, to the last digit."""

from __future__ import annotations

import csv
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import sepiida
from conftest import run_cli


def read_csv(path: Path) -> dict[str, list[float]]:
    # float() of the CLI's shortest round-trip text gives back the exact f64 it printed.
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {h: [float(r[i]) for r in body] for i, h in enumerate(header)}


@pytest.mark.parametrize(
    "scenario", ["fig15-pwm-staircase", "fig18-mass-steps", "glide-30deg"]
)
def test_every_sample_equals_the_cli_csv(cli, tmp_path, scenario):
    out = tmp_path / scenario
    run_cli(cli, "simulate", scenario, "--out", str(out), "--no-plots")
    expected = read_csv(out / "timeseries.csv")
    run = sepiida.simulate(scenario)
    assert list(run.columns) == list(expected), "columns differ from the CSV header"
    for header, values in expected.items():
        got = run[header]
        assert got.dtype == np.float64
        assert len(got) == len(values), header
        # Bit for bit, NaN included (the rest-pitch column can be NaN).
        same = (got == np.array(values)) | (np.isnan(got) & np.isnan(values))
        bad = np.flatnonzero(~same)
        assert bad.size == 0, (
            f"{header}: sample {bad[0]} is {got[bad[0]]!r}, the CLI wrote {values[bad[0]]!r}"
        )
    final = run.final()
    assert final["time_s"] == expected["time_s"][-1]
    assert final["depth_m"] == expected["depth_m"][-1]


def test_summary_matches_the_cli_summary(cli, tmp_path):
    out = tmp_path / "fig15"
    text = run_cli(cli, "simulate", "--out", str(out), "--no-plots")
    run = sepiida.simulate()
    assert run.summary.scenario == "fig15-pwm-staircase"
    assert run.summary.stop_kind == "end_of_scenario"
    # The CLI prints the step count; the same number must come back.
    assert f"{run.summary.steps}" in text.replace(",", "").replace("_", ""), text
    assert run.summary.duration_s == run["time_s"][-1]
    assert run.summary.pitch_max_deg >= run["pitch_deg"].max() - 1e-9


def test_text_and_file_inputs_give_the_same_run(repo):
    scenario = repo / "scenarios" / "paper" / "fig18-mass-steps.toml"
    vehicle = repo / "vehicles" / "sepiida.toml"
    from_files = sepiida.simulate(scenario, vehicle)
    from_text = sepiida.simulate(
        scenario_toml=scenario.read_text(), vehicle_toml=vehicle.read_text()
    )
    for h in from_files.columns:
        np.testing.assert_array_equal(from_files[h], from_text[h], err_msg=h)


def test_a_stop_depth_ends_the_run_there_as_on_the_cli(cli, repo, tmp_path):
    # The −30° glide from 2 m with the stop depth moved up to 20 m: it sinks at about
    # V sin 30° = 0.15 m/s, so it reaches 20 m well before its 300 s.
    text = (repo / "scenarios" / "paper" / "glide-30deg.toml").read_text()
    assert "depth_m = 200.0" in text
    shallow = tmp_path / "glide-to-20m.toml"
    shallow.write_text(text.replace("depth_m = 200.0", "depth_m = 20.0"))
    run = sepiida.simulate(shallow)
    assert run.summary.stop_kind == "depth_reached"
    assert run.summary.duration_s < 300.0
    assert run["depth_m"][-1] == pytest.approx(20.0, abs=1e-6)
    # Settled onto the trimmed glide: vertical speed V sin ξ of `trim`.
    glide = sepiida.trim(-30.0, 0.3)
    assert run["vertical_speed_m_s"][-1] == pytest.approx(glide.vertical_speed_m_s, rel=1e-3)
    run_cli(cli, "simulate", str(shallow), "--out", str(tmp_path / "cli"), "--no-plots")
    expected = read_csv(tmp_path / "cli" / "timeseries.csv")
    assert run.final() == {h: v[-1] for h, v in expected.items()}


def test_frame_helper_holds_the_same_values_and_units():
    import pandas as pd  # installed by .ci/run; a missing pandas fails here, never skips
    frame = sepiida.simulate_frame("fig18-mass-steps")
    run = sepiida.simulate("fig18-mass-steps")
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(run.columns)
    np.testing.assert_array_equal(frame["depth_m"].to_numpy(), run["depth_m"])
    assert frame.attrs["units"]["pitch_deg"] == "deg"
    assert frame.attrs["units"]["bladder_cm3"] == "cm³"


def test_the_gil_is_released_while_rust_runs(tmp_path, repo):
    # A long run in a thread; meanwhile this thread keeps taking timestamps. Were the GIL
    # held during the run, there would be one gap as long as the run itself.
    text = (repo / "scenarios" / "paper" / "fig15-pwm-staircase.toml").read_text()
    assert "duration_s = 500.0" in text
    # 2000 s: long enough that a stall of the whole run stands out from scheduler noise.
    text = text.replace("duration_s = 500.0", "duration_s = 2000.0")
    start = time.perf_counter()
    sepiida.simulate(scenario_toml=text)
    one_run = time.perf_counter() - start

    def worker():
        for _ in range(2):
            sepiida.simulate(scenario_toml=text)

    t = threading.Thread(target=worker)
    stamps = []
    t.start()
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    gaps = np.diff(stamps)
    assert len(stamps) > 100
    assert gaps.max() < 0.5 * one_run, (
        f"the main thread stalled {gaps.max():.3f} s during runs of {one_run:.3f} s each"
    )
