"""validation/edge_fine_step.py: the level step and the bridge keep the potential they are meant to.

The level step is a sin² force whose integral is the potential step kT δ_core / S0; the bridge puts a
notch on a straight line and reports the change in ∫ F dr, which a sin² force of the opposite
integral then cancels. Both are checked against the trapezoid integral on the table's own grid.
"""

import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "validation"))
step = pytest.importorskip("edge_fine_step")

GRID = np.round(np.arange(0.0, 3.51, 0.01), 10)  # nm, the spacing of the shipped tables


def test_the_level_step_integrates_to_kT_times_the_core_excess_over_S0():
    density, temperature = 20.0, 150.0
    r = np.linspace(0.3, 3.4, 40)
    profile = {"sub_bin_r_nm": r.tolist(), "sub_bin_density_nm3": np.where(r < 2.05, 1.012 * density, density).tolist()}
    force, excess, potential = step.level_step(GRID, profile, density, temperature, 0.06, 2.05, (2.0, 2.6))
    assert excess == pytest.approx(0.012, rel=1e-12)
    assert potential == pytest.approx(step.BOLTZMANN * temperature * 0.012 / 0.06, rel=1e-12)
    # sin² sampled every 0.01 nm over 0.6 nm: the trapezoid rule is exact for it to rounding
    assert np.trapezoid(force, GRID) == pytest.approx(potential, rel=1e-9)
    assert np.all(force[(GRID <= 2.0) | (GRID >= 2.6)] == 0.0) and np.all(force >= 0.0)


def test_a_bridged_notch_and_its_compensation_leave_the_potential_difference_unchanged():
    force = np.where((GRID > 2.0) & (GRID < 3.0), 5.0, 0.0)
    notched = force.copy()
    notched[np.isclose(GRID, 2.30)] = -2.0  # a notch one node wide: -7 kJ/mol/nm over 0.02 nm
    bridged, change = step.bridge(GRID, notched, 2.28, 2.32)
    assert np.allclose(bridged, force)
    assert change == pytest.approx(7.0 * 0.01, rel=1e-9)  # the triangle's area
    compensated = bridged + step.sin2_force(GRID, -change, (2.0, 2.6))
    assert np.trapezoid(compensated, GRID) == pytest.approx(np.trapezoid(notched, GRID), rel=1e-9)
