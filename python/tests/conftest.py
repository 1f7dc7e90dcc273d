"""Shared fixtures: the repository, and the CLI to compare with.

The CLI is `$ENDOPLAN_CLI` when set (CI points it at the binary `cargo test` built), else
`cargo run -q -p endoplan --` from the repository root.
"""

import json
import os
import shlex
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def cli_command():
    """The command that runs the endoplan CLI, as a list."""
    given = os.environ.get("ENDOPLAN_CLI")
    if given:
        return shlex.split(given)
    return ["cargo", "run", "-q", "-p", "endoplan", "--"]


def run_cli(*args, check=True):
    """Runs the CLI with `args` from the repository root; returns the completed process."""
    proc = subprocess.run(
        [*cli_command(), *map(str, args)], cwd=REPO, capture_output=True, text=True, timeout=600
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"endoplan {' '.join(map(str, args))} exited {proc.returncode}: {proc.stderr}")
    return proc


def cli_json(*args):
    """The CLI's `--json --no-record` document of a single run with `args`."""
    return json.loads(run_cli("--json", "--no-record", *args).stdout)


def without_times(document):
    """`document` (a single run's JSON) without the planning times, which differ run to run, and
    without the plan the CLI's documents carry (the package's documents do not carry it yet)."""
    doc = json.loads(json.dumps(document))
    doc.pop("plan", None)
    for run in doc["runs"]:
        run.pop("wall_time_s")
    return doc


@pytest.fixture
def cli():
    """The helpers to run the CLI."""

    class Cli:
        run = staticmethod(run_cli)
        json = staticmethod(cli_json)

    return Cli
