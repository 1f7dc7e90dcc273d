"""Runs a notebook headless, as CI does: every cell in order in a fresh kernel (nbclient), in a
working folder of its own, failing on the first cell that raises; then lists the .rrd files it
wrote there (CI verifies them with `rerun rrd verify`).

    python python/tools/run_notebook.py examples/python/paper.ipynb --cwd OUT [--timeout 600]

Needs nbclient and ipykernel in the running Python (the kernel is this interpreter's).
"""

import argparse
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("notebook", type=Path)
    parser.add_argument("--cwd", type=Path, required=True, help="the kernel's working folder (created)")
    parser.add_argument("--timeout", type=int, default=600, help="seconds per cell")
    args = parser.parse_args()
    args.cwd.mkdir(parents=True, exist_ok=True)
    nb = nbformat.read(args.notebook, as_version=4)
    client = NotebookClient(
        nb, timeout=args.timeout, kernel_name="python3", resources={"metadata": {"path": str(args.cwd)}}
    )
    start = time.monotonic()
    client.execute()
    cells = sum(1 for c in nb.cells if c.cell_type == "code")
    print(f"{args.notebook}: {cells} code cells ran in {time.monotonic() - start:.1f} s")
    written = sorted(args.cwd.glob("*.rrd"))
    for p in written:
        print(f"  wrote {p} ({p.stat().st_size} bytes)")
    if not written:
        print(f"{args.notebook} wrote no .rrd file in {args.cwd}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
