"""`make install` reinstalls only when the package's sources changed (issue 13: it reinstalled on every call)."""

import os
import shutil
import subprocess
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_install_is_up_to_date_after_its_stamp_and_out_of_date_after_a_source_change(tmp_path):
    venv = tmp_path / "venv"
    venv.mkdir()

    def up_to_date():  # make -q: exit 0 when nothing would run (nothing is run: -n)
        return subprocess.run(["make", "-q", "-n", "install", f"VENV={venv}"], cwd=ROOT,
                              capture_output=True).returncode == 0

    assert not up_to_date()  # no stamp yet: an install is due
    (venv / ".installed").touch()
    assert up_to_date()
    assert up_to_date()  # a second call: still nothing to do
    future = time.time() + 3600
    os.utime(venv / ".installed", (future - 7200, future - 7200))  # older than setup.py
    os.utime(os.path.join(ROOT, "setup.py"))
    assert not up_to_date()
