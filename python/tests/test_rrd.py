"""Recordings from Python: `Plan.save_rrd`, `Plan.to_rrd`, `Sweep.save_rrd` write what the CLI's
`--save` writes (the same entities, components and blueprint; `rerun rrd verify` accepts them;
the CLI runs a Python recording's plan again to the same numbers), and `show()` hands the bytes to
Rerun's notebook viewer or says in one line what to install.

The Rerun CLI is `$ENDOPLAN_RERUN` when set (CI points it at its rerun-sdk 0.36.3), else `rerun`
on PATH; without it the checks that need it are skipped, saying so.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import types

import pytest

import endoplan
from endoplan import notebook
from conftest import without_times

needs_recorder = pytest.mark.skipif(
    not endoplan.has_recorder, reason="this build has no recorder (built with --no-default-features, docs/python.md)"
)

# A problem that plans in well under a second, with two runs (one guarded) and crossings.
FLAGS = ["--target", "0.5,0.8,-0.3", "--steps", "300", "--algorithm", "pinv,dc+guard", "--max-iter", "2000"]
KEYWORDS = dict(target=(0.5, 0.8, -0.3), steps=300, runs=("pinv", "dc+guard"), max_iter=2000)
GRID = "0.5:1.5:2,0.5:1.5:2"


def rerun_cli():
    """The Rerun CLI's path, or None."""
    return os.environ.get("ENDOPLAN_RERUN") or shutil.which("rerun")


def rerun(*args):
    """Runs the Rerun CLI with its config in a scratch HOME; returns the completed process."""
    exe = rerun_cli()
    if exe is None:
        pytest.skip("the Rerun CLI is not installed (pip install rerun-sdk==0.36.3, or set ENDOPLAN_RERUN)")
    with tempfile.TemporaryDirectory() as home:
        env = dict(os.environ, HOME=home, XDG_RUNTIME_DIR=home, RERUN_ANALYTICS="false")
        subprocess.run([exe, "analytics", "disable"], env=env, capture_output=True, timeout=120)
        return subprocess.run([exe, *map(str, args)], env=env, capture_output=True, text=True, timeout=300)


def verify(path):
    proc = rerun("rrd", "verify", path)
    assert proc.returncode == 0, f"rerun rrd verify {path}: {proc.stdout}{proc.stderr}"


# Ids that change from one recording to the next: blueprint view and container ids (UUIDs), and
# long hexadecimal ids.
IDS = re.compile(r"[0-9a-fA-F]{8}-?[0-9a-fA-F]{4}-?[0-9a-fA-F]{4}-?[0-9a-fA-F]{4}-?[0-9a-fA-F]{12}|[0-9a-fA-F]{16,}")
CHUNK = re.compile(r"^Chunk\(\S+\) with \d+ rows \([^)]*\) - (.*)$")
STORE = re.compile(r'StoreId\(\s*(\w+),\s*"([^"]*)"')


def layout(path):
    """What a recording is made of, whatever the numbers: its stores (the recording, the
    blueprint: kind and application id) and, chunk by chunk, the entity paths with their data
    columns, from `rerun rrd print -v` (how the batcher cut the rows into chunks aside)."""
    proc = rerun("rrd", "print", "-v", path)
    assert proc.returncode == 0, proc.stderr
    stores = {m.groups() for m in STORE.finditer(proc.stdout)}
    chunks = {IDS.sub("ID", m.group(1)) for line in proc.stdout.splitlines() if (m := CHUNK.match(line))}
    assert stores and chunks, f"rerun rrd print -v {path} printed no stores or chunks"
    return stores, chunks


def assert_same_layout(mine, theirs):
    (ms, mc), (ts, tc) = layout(mine), layout(theirs)
    assert ms == ts, f"stores: {ms} vs {ts}"
    assert mc == tc, f"only in {mine.name}: {sorted(mc - tc)}; only in {theirs.name}: {sorted(tc - mc)}"


@pytest.fixture(scope="module")
def planned():
    return endoplan.plan(**KEYWORDS)


@pytest.fixture(scope="module")
def saved(planned, tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "python.rrd"
    planned.save_rrd(path)
    return path


@needs_recorder
def test_save_rrd_writes_a_recording_rerun_accepts(saved):
    assert saved.stat().st_size > 10_000
    verify(saved)
    # Written atomically: nothing but the file beside it.
    assert [p.name for p in saved.parent.iterdir()] == ["python.rrd"]


@needs_recorder
def test_save_rrd_has_the_clis_entities_components_and_blueprint(saved, cli, tmp_path):
    theirs = tmp_path / "cli.rrd"
    cli.run(*FLAGS, "--save", theirs)
    assert_same_layout(saved, theirs)


@needs_recorder
def test_the_cli_plans_a_python_recording_again_to_the_same_numbers(planned, saved, cli):
    assert without_times(cli.json("--plan", saved)) == without_times(planned.to_dict())


@needs_recorder
def test_to_rrd_gives_the_bytes_of_a_recording(planned, saved, tmp_path):
    data = planned.to_rrd()
    assert isinstance(data, bytes) and data[:4] == saved.read_bytes()[:4]
    path = tmp_path / "bytes.rrd"
    path.write_bytes(data)
    verify(path)
    assert_same_layout(path, saved)


@needs_recorder
def test_save_rrd_to_a_missing_folder_is_an_os_error_in_one_line(planned, tmp_path):
    target = tmp_path / "no" / "such" / "p.rrd"
    with pytest.raises(OSError) as e:
        planned.save_rrd(target)
    message = str(e.value)
    assert "\n" not in message and str(target) in message and "does not exist" in message
    assert not target.parent.exists()


@needs_recorder
def test_sweep_save_rrd_writes_what_endoplan_sweep_writes(cli, tmp_path):
    mine, theirs = tmp_path / "python-sweep.rrd", tmp_path / "cli-sweep.rrd"
    sweep = endoplan.sweep(grid=GRID, steps=300, max_iter=2000)
    sweep.save_rrd(mine)
    verify(mine)
    cli.run("sweep", "--grid", GRID, "--steps", "300", "--max-iter", "2000", "--quiet", "--save", theirs)
    assert_same_layout(mine, theirs)
    assert sweep.to_rrd()[:4] == mine.read_bytes()[:4]


class FakeViewer:
    """Stands in for `rerun_notebook.Viewer`: keeps what it is given."""

    made = []

    def __init__(self, *, width, height):
        self.size = (width, height)
        self.data = []
        FakeViewer.made.append(self)

    def send_rrd(self, data):
        self.data.append(data)


@needs_recorder
def test_show_sends_the_recording_to_the_notebook_viewer(planned, monkeypatch):
    monkeypatch.setitem(sys.modules, "rerun_notebook", types.SimpleNamespace(Viewer=FakeViewer))
    FakeViewer.made.clear()
    assert planned.show() is None
    planned.show(width=500, height="auto")
    first, second = FakeViewer.made
    assert first.size == (notebook.WIDTH, notebook.HEIGHT) and second.size == (500, "auto")
    assert len(first.data) == 1 and first.data[0][:4] == planned.to_rrd()[:4]


def test_show_without_the_notebook_viewer_says_what_to_install_in_one_line(planned, monkeypatch):
    # None in sys.modules makes `import rerun_notebook` raise ImportError.
    monkeypatch.setitem(sys.modules, "rerun_notebook", None)
    for result in (planned, endoplan.sweep(grid="1:1:1,1:1:1", steps=100, max_iter=10)):
        with pytest.raises(ModuleNotFoundError) as e:
            result.show()
        message = str(e.value)
        assert "\n" not in message and 'pip install "rerun-sdk[notebook]==0.36.3"' in message


@pytest.mark.skipif(endoplan.has_recorder, reason="this build has the recorder")
def test_without_the_recorder_each_recording_says_how_to_build_it_in_one_line(planned, tmp_path):
    sweep = endoplan.sweep(grid="1:1:1,1:1:1", steps=100, max_iter=10)
    for call in (lambda: planned.save_rrd(tmp_path / "p.rrd"), planned.to_rrd, lambda: sweep.save_rrd(tmp_path / "s.rrd")):
        with pytest.raises(RuntimeError) as e:
            call()
        assert "\n" not in str(e.value) and "reinstall it with `pip install ./python`" in str(e.value)
    assert list(tmp_path.iterdir()) == []
