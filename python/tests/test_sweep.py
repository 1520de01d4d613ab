"""sweep: the sepiida-sweep library from Python, against the CLI and against simulate."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import sepiida
from conftest import run_cli

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SMALL = EXAMPLES / "fig15-drag-small.toml"


@pytest.fixture(scope="module")
def small_spec(tmp_path_factory) -> Path:
    # The example spec cut to 12 members: enough for shards of unequal size.
    text = SMALL.read_text().replace("members = 96", "members = 12")
    assert "members = 12" in text
    path = tmp_path_factory.mktemp("spec") / "small.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def whole(small_spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "whole.parquet"
    return sepiida.sweep(small_spec, out=out, threads=2), out


def test_rows_and_columns(whole):
    rows, _ = whole
    assert len(rows) == rows.members == 12
    assert rows.parameters == ["vehicle.hydrodynamics.k_d0", "vehicle.movable_mass.mass_kg"]
    assert rows.metrics == ["pitch_min_deg", "pitch_max_deg", "final_depth_m"]
    assert list(rows.columns)[:10] == [
        "member", "seed", "error", "invalid_input", "end", "end_time_s", "abort_cause",
        "abort_time_s", "max_depth_m", "time_outside_envelope_s",
    ]
    np.testing.assert_array_equal(rows["member"], np.arange(12, dtype=np.uint64))
    assert rows.failed() == []
    assert set(rows["end"]) == {"end of scenario"}
    mass = rows["vehicle.movable_mass.mass_kg"]
    assert mass.min() >= 1.9855 and mass.max() <= 2.1945
    # A heavier battery pitches the staircase further: extremes differ between members.
    assert np.ptp(rows["pitch_max_deg"]) > 0


def test_python_writes_the_bytes_the_cli_writes(small_spec, whole, cli, tmp_path):
    _, py_file = whole
    run_cli(cli, "sweep", str(small_spec), "--out", str(tmp_path), "--no-plots")
    cli_file = tmp_path / "results.parquet"
    assert cli_file.read_bytes() == py_file.read_bytes()
    back = sepiida.read_sweep(cli_file, small_spec)
    assert back.equals(whole[0])


def test_thread_count_and_shards_do_not_change_a_row(small_spec, whole, tmp_path):
    rows, whole_file = whole
    assert sepiida.sweep(small_spec, threads=1).equals(rows)
    parts, files = [], []
    for i in range(5):
        f = tmp_path / f"shard-{i}.parquet"
        parts.append(sepiida.sweep(small_spec, shard=(i, 5), threads=1, out=f))
        files.append(f)
    assert [len(p) for p in parts] == [b - a for a, b in sepiida.shard_ranges(12, 5)]
    # Joined in any order of arrival.
    assert sepiida.SweepResult.concat(reversed(parts)).equals(rows)
    merged = tmp_path / "merged.parquet"
    assert sepiida.merge_sweep(files, merged, small_spec) == 12
    assert merged.read_bytes() == whole_file.read_bytes()
    with pytest.raises(ValueError, match="not members 0..11 once each"):
        sepiida.SweepResult.concat(parts[:4])


def test_a_member_at_the_nominal_values_is_the_plain_simulation(tmp_path):
    # A one-member grid at the paper vehicle's own values: its metrics must be the min, max
    # and final of simulate()'s columns. Sweep members are integrated four lanes at a time
    # (sepiida-sim's batch integrator), whose vector atan2/sin_cos differ from libm's in the
    # last bits: equal to the 1e-12 bound sepiida-sim's batch tests hold it to.
    text = SMALL.read_text()
    text = text.replace('method = "monte-carlo"', 'method = "grid"').replace("members = 96\n", "")
    text = re.sub(
        r'distribution = "normal"\nmean = 4.4214\nsd = 0.44214', "values = [4.4214]", text
    )
    text = re.sub(r'distribution = "uniform"\nmin = 1.9855\nmax = 2.1945', "values = [2.09]", text)
    spec = tmp_path / "nominal.toml"
    spec.write_text(text)
    rows = sepiida.sweep(spec)
    assert len(rows) == 1, rows.columns
    run = sepiida.simulate("fig15-pwm-staircase")
    assert rows["pitch_min_deg"][0] == pytest.approx(run["pitch_deg"].min(), rel=1e-12, abs=1e-12)
    assert rows["pitch_max_deg"][0] == pytest.approx(run["pitch_deg"].max(), rel=1e-12, abs=1e-12)
    assert rows["final_depth_m"][0] == pytest.approx(run["depth_m"][-1], rel=1e-12, abs=1e-12)
    assert rows["end_time_s"][0] == run["time_s"][-1]


def test_spec_text_and_file_agree(small_spec, whole):
    from_text = sepiida.sweep(spec_toml=small_spec.read_text(), base_dir=small_spec.parent)
    assert from_text.equals(whole[0])


def test_bad_spec_names_the_file_and_the_field(small_spec, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(small_spec.read_text().replace("sd = 0.44214", "sd = -1.0"))
    with pytest.raises(ValueError) as e:
        sepiida.sweep(bad)
    assert str(bad) in str(e.value)
    assert "parameter[0].sd" in str(e.value), str(e.value)
    with pytest.raises(ValueError, match=r"0 ≤ index < count"):
        sepiida.sweep(small_spec, shard=(3, 3))
    with pytest.raises(OSError, match="cannot read"):
        sepiida.sweep(tmp_path / "missing.toml")


def test_frame_has_one_row_per_member(whole):
    import pandas  # noqa: F401  installed by .ci/run; a missing pandas fails, never skips
    frame = whole[0].to_pandas()
    assert len(frame) == 12
    assert list(frame.columns) == list(whole[0].columns)


def test_equals_sees_one_changed_bit(whole):
    rows, _ = whole
    columns = dict(rows.columns)
    changed = columns["pitch_max_deg"].copy()
    changed[5] = np.nextafter(changed[5], np.inf)
    columns["pitch_max_deg"] = changed
    other = sepiida.SweepResult(
        columns=columns,
        name=rows.name,
        members=rows.members,
        parameters=rows.parameters,
        metrics=rows.metrics,
        spec_text=rows.spec_text,
    )
    assert not rows.equals(other)
    assert rows.equals(sepiida.SweepResult(**{**rows.__dict__, "columns": dict(rows.columns)}))


def test_series_file_is_the_clis(small_spec, cli, tmp_path):
    # The same spec with [series]: Python's out= writes series.parquet beside the results,
    # byte for byte the CLI's.
    spec = tmp_path / "with-series.toml"
    spec.write_text(
        small_spec.read_text() + '\n[series]\nevery_s = 2.0\ncolumns = ["pitch_deg"]\n'
    )
    py_dir = tmp_path / "py"
    py_dir.mkdir()
    sepiida.sweep(spec, out=py_dir / "results.parquet", threads=2)
    cli_dir = tmp_path / "cli"
    run_cli(cli, "sweep", str(spec), "--out", str(cli_dir), "--no-plots")
    py_series = (py_dir / "series.parquet").read_bytes()
    assert len(py_series) > 1000
    assert py_series == (cli_dir / "series.parquet").read_bytes()
