"""Shared fixtures of the Python tests: the repository, the shared benchmark files and the
`tandem` command line (built from this repository, so that its numbers can be compared)."""

import os
import subprocess
from pathlib import Path

import pytest

import tandem

REPO = Path(__file__).resolve().parents[3]

#: `paper` with two human types (a Boltzmann-rational one and closest-first): the hidden part
#: is (type, intention).
TYPED = tandem.scenario("paper").replace('name = "paper"', 'name = "paper-typed"') + """
[[human_types]]
name = "rational"
prior = 0.5
kind = "boltzmann"

[[human_types]]
name = "closest"
prior = 0.5
kind = "closest-first"
"""
DATA = Path(__file__).resolve().parent / "data"


def shared_pomdp_dir():
    """The shared benchmark directory (TANDEM_SHARED_POMDP, or ../shared/pomdp beside the
    clone). Missing, it skips the test, except under CI, where it fails: the checks against
    published values must not pass silently there (as tandem-testkit does in Rust)."""
    given = os.environ.get("TANDEM_SHARED_POMDP")
    path = Path(given) if given else REPO.parent / "shared" / "pomdp"
    if path.is_dir():
        return path
    message = f"the shared benchmark problems are not at {path} (set TANDEM_SHARED_POMDP)"
    if os.environ.get("CI"):
        pytest.fail("CI is set but " + message)
    pytest.skip(message)


def require(module):
    """Imports an optional dependency of a test module (Gymnasium, PettingZoo, pyarrow, Dask,
    Ray); missing, it skips the module, except under CI, where it fails: CI installs them
    all, so that nothing is skipped there."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as e:
        if os.environ.get("CI"):
            pytest.fail(f"CI is set but {module} is not installed: {e}", pytrace=False)
        pytest.skip(f"{module} is not installed", allow_module_level=True)


@pytest.fixture
def shared():
    return shared_pomdp_dir()


@pytest.fixture
def tiger_path(shared):
    return shared / "tiger.95.POMDP"


@pytest.fixture
def tiger(tiger_path):
    return tandem.load(str(tiger_path))


@pytest.fixture(scope="session")
def paper():
    return tandem.load("paper")


@pytest.fixture(scope="session")
def cli():
    """The `tandem` binary of this repository, brought up to date by cargo (a no-op when the
    cargo tests have just built it), or TANDEM_BIN."""
    given = os.environ.get("TANDEM_BIN")
    if given:
        return given
    subprocess.run(
        ["cargo", "build", "--release", "--locked", "-p", "tandem-cli", "--bin", "tandem"],
        cwd=REPO,
        check=True,
    )
    return str(REPO / "target" / "release" / "tandem")


def run_cli(cli, *args):
    """Runs the `tandem` command line and returns its JSON output."""
    import json

    out = subprocess.run(
        [cli, *args, "--json", "--progress", "none"],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout)


@pytest.fixture(scope="session")
def cli_solve(cli, tmp_path_factory):
    """`tandem solve MODEL --solver S ... -o FILE`: returns (FILE, its JSON report)."""
    cache = {}

    def solve(model, solver, *flags):
        key = (model, solver, flags)
        if key not in cache:
            path = tmp_path_factory.mktemp("policies") / f"{solver}.policy"
            report = run_cli(cli, "solve", model, "--solver", solver, *flags, "-o", str(path))
            cache[key] = (path, report)
        return cache[key]

    return solve
