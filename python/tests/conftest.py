"""Shared fixtures: the repository's files and the `sepiida` command line to compare with.

The comparisons need the CLI binary built from the same checkout. Set SEPIIDA_CLI to it, or
build it (`cargo build -p sepiida`) so that target/debug/sepiida or target/release/sepiida
exists; without one the comparison tests fail with that message rather than skip.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def cli() -> Path:
    given = os.environ.get("SEPIIDA_CLI")
    if given:
        path = Path(given)
        if not path.is_file():
            pytest.fail(f"SEPIIDA_CLI={given} is not a file")
        return path
    candidates = [REPO / "target" / p / "sepiida" for p in ("debug", "release")]
    found = [c for c in candidates if c.is_file()]
    if not found:
        pytest.fail(
            "these tests compare with the sepiida CLI: build it (cargo build -p sepiida) "
            "or set SEPIIDA_CLI to the binary"
        )
    # The newest, so that a stale build of the other profile is not the one compared.
    return max(found, key=lambda c: c.stat().st_mtime)


def run_cli(cli: Path, *args: str, ok_codes: tuple[int, ...] = (0,)) -> str:
    done = subprocess.run(
        [str(cli), *args], capture_output=True, text=True, check=False
    )
    if done.returncode not in ok_codes:
        raise AssertionError(
            f"sepiida {' '.join(args)} exited {done.returncode}:\n{done.stderr}"
        )
    return done.stdout
