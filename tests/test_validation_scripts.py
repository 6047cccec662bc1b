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


#: The random walk's single 500 ps runs, pooled by pool_vacf_tails.py (docs/validation.md §7c).
SINGLE_RUNS = ("vacf_tails_random_walk_default_box13.9_seed", "vacf_tails_random_walk_default_box20.9_seed")


def test_vacf_figures_redraw_from_the_stored_results_with_an_exponent_or_a_reason(tmp_path):
    """Every stored VACF run with curves refits to its recorded exponent (same data, same fit: to 1e-6)
    or, where its tail changes sign in the window (pure MPC in the 7 nm box), to a stated reason;
    no label says "nan". The redraw writes only the figure it is asked for."""
    sys.path.insert(0, os.path.join(ROOT, "validation"))
    try:
        from _vacf_figure import entries_from_results, refit
    finally:
        sys.path.pop(0)
    stored = sorted(glob.glob(os.path.join(ROOT, "validation", "results", "vacf_tails*_curves.npz")))
    assert len(stored) >= 5
    reasons = {}
    for curves in stored:
        for entry in entries_from_results(curves.replace("_curves.npz", ".json")):
            fit = refit(entry)
            assert "nan" not in fit.label(entry.get("exponent_error_blocks")).lower()
            if fit.ok:
                assert fit.exponent == pytest.approx(entry["exponent"], abs=1e-6)
            else:
                reasons[(os.path.basename(curves), entry["system"])] = fit.reason
                if os.path.basename(curves).startswith(SINGLE_RUNS):
                    # a single 500 ps run in the 8-20 ps window may have none: as recorded, for that reason
                    assert entry["exponent"] is None and entry["fit_reason"] == fit.reason
    # pure MPC in the 7 nm box (stored before reasons were recorded) is the only other one without
    assert ("vacf_tails_exponents_curves.npz", "mpc") in reasons
    assert "changes sign" in reasons[("vacf_tails_exponents_curves.npz", "mpc")]
    assert all(key == ("vacf_tails_exponents_curves.npz", "mpc")
               or key[0].startswith(SINGLE_RUNS) for key in reasons)
    before = tree_snapshot()
    figure = tmp_path / "tails.png"
    done = subprocess.run([sys.executable, "vacf_tails.py", "--redraw", "results/vacf_tails_exponents_b.json",
                           "--figure", str(figure)], cwd=os.path.join(ROOT, "validation"), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert figure.stat().st_size > 10_000 and tree_snapshot() == before
