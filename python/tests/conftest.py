"""Shared fixtures: the repository's examples and the CLI binary the comparisons run."""

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def cli_binary() -> pathlib.Path:
    """The release CLI (`cargo build --release`, or `SPRINGNET_BIN`)."""
    path = pathlib.Path(os.environ.get("SPRINGNET_BIN", ROOT / "target" / "release" / "springnet"))
    if not path.is_file():
        pytest.fail(f"{path} is missing: build the CLI first (cargo build --release) or set SPRINGNET_BIN")
    return path


@pytest.fixture
def cli(tmp_path):
    """Runs `springnet run ARGS --out DIR --no-plots` and returns DIR."""

    def run(*args: str) -> pathlib.Path:
        out = tmp_path / f"cli-{len(list(tmp_path.iterdir()))}"
        subprocess.run(
            [str(cli_binary()), "run", *map(str, args), "--out", str(out), "--no-plots"],
            check=True,
            capture_output=True,
        )
        return out

    return run


@pytest.fixture
def homework(tmp_path):
    """A copy of examples/homework-X (so that tests may edit it)."""

    def copy(which: str) -> pathlib.Path:
        target = tmp_path / f"homework-{which}"
        shutil.copytree(EXAMPLES / f"homework-{which}", target)
        return target

    return copy
