"""trim: the numbers `sepiida trim` prints, and its refusals as ValueError."""

from __future__ import annotations

import re

import pytest

import sepiida
from conftest import run_cli


def cli_numbers(text: str) -> dict[str, str]:
    # "  angle of attack α    4.21 deg" → {"angle of attack α": "4.21"}
    out = {}
    for line in text.splitlines():
        m = re.match(r"^  (\S.*?)\s{2,}(-?\d+(?:\.\d+)?)", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def same_as_printed(printed: str, value: float) -> bool:
    # The value rounded to as many decimals as the CLI printed reads the same.
    places = len(printed.split(".")[1]) if "." in printed else 0
    return f"{value:.{places}f}" == printed


@pytest.mark.parametrize("angle,speed", [(-30.0, 0.3), (25.0, 0.2), (-45.0, 0.5)])
def test_trim_matches_the_cli(cli, angle, speed):
    text = run_cli(
        cli, "trim", "--glide-angle", str(angle), "--speed", str(speed), ok_codes=(0, 3)
    )
    printed = cli_numbers(text)
    g = sepiida.trim(angle, speed)
    # Each value at the precision the CLI prints it.
    assert same_as_printed(printed["glide path ξ"], g.glide_path_deg), "glide path ξ"
    assert same_as_printed(printed["speed V"], g.speed_m_s), "speed V"
    assert same_as_printed(printed["angle of attack α"], g.angle_of_attack_deg), "angle of attack α"
    assert same_as_printed(printed["pitch θ"], g.pitch_deg), "pitch θ"
    assert same_as_printed(printed["net heaviness m0"], g.net_heaviness_kg), "net heaviness m0"
    assert same_as_printed(printed["bladder volume"], g.bladder_cm3), "bladder volume"
    assert same_as_printed(printed["r_p1"], g.r_p1_cm), "r_p1"
    assert same_as_printed(printed["r_m"], g.r_m_cm), "r_m"
    assert same_as_printed(printed["PWM"], g.pwm), "PWM"
    assert same_as_printed(printed["horizontal speed"], g.horizontal_speed_m_s), "horizontal speed"
    assert same_as_printed(printed["vertical speed"], g.vertical_speed_m_s), "vertical speed"
    shortfalls = [l[len("NOT FLYABLE: ") :] for l in text.splitlines() if l.startswith("NOT FLYABLE: ")]
    assert g.shortfalls == shortfalls
    assert g.flyable == (not shortfalls)


def test_steady_glide_balances_weight_and_pitch():
    # θ = ξ + α, and the vertical and horizontal speeds make up V.
    g = sepiida.trim(-30.0, 0.3)
    assert g.pitch_deg == pytest.approx(g.glide_path_deg + g.angle_of_attack_deg, abs=1e-12)
    assert (g.horizontal_speed_m_s**2 + g.vertical_speed_m_s**2) ** 0.5 == pytest.approx(0.3)
    assert g.net_heaviness_kg > 0, "a descending glide needs a heavy vehicle"
    up = sepiida.trim(30.0, 0.3)
    assert up.net_heaviness_kg < 0, "an ascending glide needs a light vehicle"


def test_a_glide_the_vehicle_cannot_fly_comes_back_with_its_shortfalls():
    g = sepiida.trim(-30.0, 1.5)
    assert not g.flyable
    assert any("bladder" in s or "stroke" in s for s in g.shortfalls), g.shortfalls


def test_an_impossible_request_raises_value_error_with_the_range():
    with pytest.raises(ValueError, match=r"`speed_m_s` = 20 is not allowed: \(0, 10\] m/s"):
        sepiida.trim(-30.0, 20.0)
    with pytest.raises(ValueError, match="cannot fly level"):
        sepiida.trim(0.0, 0.3)
