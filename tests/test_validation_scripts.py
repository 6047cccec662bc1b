"""Every validation script answers --help without computing or writing anything.

The scripts take minutes to hours, so the suite runs none of them; it checks only that each one
imports, parses its arguments and exits 0 on --help, and that --help writes no file (three of
them once overwrote their results when asked for help).
"""

import glob
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPTS = sorted(path for path in glob.glob(os.path.join(ROOT, "validation", "*.py"))
                 if not os.path.basename(path).startswith("_"))


def tree_snapshot():
    return {path: os.stat(path).st_mtime_ns for folder in ("validation/results", "docs/figures")
            for path in glob.glob(os.path.join(ROOT, folder, "*"))}


@pytest.mark.parametrize("script", SCRIPTS, ids=os.path.basename)
def test_help_exits_zero_and_writes_nothing(script):
    before = tree_snapshot()
    done = subprocess.run([sys.executable, script, "--help"], cwd=os.path.dirname(script), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("usage:")
    assert tree_snapshot() == before
