"""Shared fixtures: the source tree, the CLI binary and its outputs."""
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("SMASIM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = Path(os.environ.get("SMASIM_BINARY", SOURCE / "build" / "app" / "smasim"))
SCENARIOS = SOURCE / "data" / "scenarios"


@pytest.fixture(scope="session")
def source() -> Path:
    return SOURCE


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(BINARY), *args], capture_output=True, text=True)


@pytest.fixture(scope="session")
def cli_run(tmp_path_factory):
    """`smasim run SCENARIO -o FILE` once per scenario file; returns the file."""
    cache = {}
    d = tmp_path_factory.mktemp("cli")

    def get(scenario: Path) -> Path:
        if scenario not in cache:
            out = d / (scenario.stem + ".h5")
            p = run_cli("run", str(scenario), "-o", str(out), "-q")
            assert p.returncode == 0, p.stderr
            cache[scenario] = out
        return cache[scenario]

    return get
