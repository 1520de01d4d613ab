"""Bad input becomes a Python exception with the Rust message: file, key, allowed range."""

from __future__ import annotations

import re

import pytest

import sepiida


def edited_vehicle(repo, tmp_path, old: str, new: str):
    text = (repo / "vehicles" / "sepiida.toml").read_text()
    assert old in text, old
    path = tmp_path / "bad-vehicle.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_out_of_range_vehicle_value_names_file_key_and_range(repo, tmp_path):
    path = edited_vehicle(repo, tmp_path, "total_kg = 10.85", "total_kg = -3.0")
    for call in (lambda: sepiida.trim(-30.0, 0.3, path), lambda: sepiida.simulate(vehicle=path)):
        with pytest.raises(ValueError) as e:
            call()
        msg = str(e.value)
        assert f"vehicle file {path}" in msg
        assert "`mass.total_kg` = -3 is not allowed: (0, 10000] kg" in msg, msg


def test_misspelt_vehicle_key_is_named_with_its_line(repo, tmp_path):
    path = edited_vehicle(repo, tmp_path, "total_kg = 10.85", "totl_kg = 10.85")
    with pytest.raises(ValueError, match=re.escape(str(path))) as e:
        sepiida.simulate(vehicle=path)
    assert "totl_kg" in str(e.value)
    assert "line" in str(e.value)


def test_bad_scenario_value_names_the_key(repo, tmp_path):
    text = (repo / "scenarios" / "paper" / "fig15-pwm-staircase.toml").read_text()
    bad = tmp_path / "bad-scenario.toml"
    bad.write_text(re.sub(r"duration_s = [0-9.]+", "duration_s = -5.0", text, count=1))
    with pytest.raises(ValueError) as e:
        sepiida.simulate(bad)
    assert f"scenario file {bad}" in str(e.value)
    assert "duration_s" in str(e.value)


def test_bad_toml_text_says_it_was_text():
    with pytest.raises(ValueError, match=r"vehicle text \(vehicle_toml=\)"):
        sepiida.trim(-30.0, 0.3, vehicle_toml="[vehicle]\nname = 3\n")


def test_missing_files_raise_os_error_with_the_path(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(OSError, match=re.escape(f"vehicle file {missing}: cannot read")):
        sepiida.trim(-30.0, 0.3, missing)
    with pytest.raises(OSError, match="not a built-in scenario name either"):
        sepiida.simulate(missing)


def test_path_and_text_together_are_refused(repo):
    with pytest.raises(ValueError, match="not both"):
        sepiida.simulate(vehicle=repo / "vehicles" / "sepiida.toml", vehicle_toml="")


def test_builtin_scenario_names_are_listed():
    assert sepiida.scenarios() == [
        "fig15-pwm-staircase",
        "fig18-mass-steps",
        "fig21-pwm-cycle",
        "glide-30deg",
    ]


def test_a_bad_lifting_surface_is_refused_by_trim_and_simulate_alike(repo, tmp_path):
    # The hull tool's tables are the model's to check: every command refuses them alike.
    path = edited_vehicle(repo, tmp_path, "span_mm = 163.7", "span_mm = -10.0")
    for call in (lambda: sepiida.trim(-30.0, 0.3, path), lambda: sepiida.simulate(vehicle=path)):
        with pytest.raises(ValueError) as e:
            call()
        msg = str(e.value)
        assert (
            f"vehicle file {path}: `lifting_surface[0].span_mm` = -10 is not allowed: (0, 10000] mm"
            in msg
        ), msg
