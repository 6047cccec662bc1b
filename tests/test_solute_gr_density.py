"""validation/solute_gr_density.py splits a g(r) into the core's density and the structure at it.

Fed made-up runs whose answer is known: a coupled box whose core is 2% denser than the atomistic
box's and whose structure is the same has its raw g(r) 2% high and its g(r) over the core's
density equal to the atomistic one.
"""

import os
import sys

import numpy as np
import pytest
from scipy import stats

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "validation"))
split = pytest.importorskip("solute_gr_density")

RADII = np.linspace(0.01, 1.49, 75)
EDGES = 3.5 * np.cbrt(np.linspace(0.0, 1.0, 51))  # equal-volume shells out to 3.5 nm


def made_up_run(seed, core_excess, noise=1e-4):
    rng = np.random.default_rng(seed)
    structure = 1.0 + 0.8 * np.exp(-((RADII - 0.37) / 0.03) ** 2) * (RADII > 0.3)
    middles = 0.5 * (EDGES[1:] + EDGES[:-1])
    profile = np.where((middles > 1.0) & (middles < 2.2), 1.0 + core_excess, 1.0)
    return {"kind": "coupled" if core_excess else "atomistic", "seed": seed, "follow_interval": 10,
            "g_r_nm": RADII.tolist(), "g": ((1.0 + core_excess) * structure + rng.normal(0, noise, RADII.size)).tolist(),
            "profile_edges_nm": EDGES.tolist(), "solvent_density_profile": profile.tolist(),
            "end_to_end_bin_edges_nm": [0.0, 1.0, 2.0, 3.0],
            "end_to_end_histogram_per_nm": (np.array([0.2, 0.5, 0.3]) + rng.normal(0, noise, 3)).tolist()}


def test_a_denser_core_lifts_the_raw_g_and_leaves_the_g_over_its_density_unchanged():
    atomistic = split.summary([made_up_run(seed, 0.0) for seed in range(4)], (1.2, 2.0))
    coupled = split.summary([made_up_run(seed, 0.02) for seed in range(4, 8)], (1.2, 2.0))
    assert coupled["core_density_excess"] == pytest.approx(0.02, abs=1e-12)
    assert atomistic["core_density_excess"] == pytest.approx(0.0, abs=1e-12)
    raw, _, _ = split.compared(coupled, atomistic)["raw"]
    scaled, error, z = split.compared(coupled, atomistic)["over_core_density"]
    assert coupled["raw_tail"] - atomistic["raw_tail"] == pytest.approx(0.02, abs=5e-4)  # noise 1e-4 per bin
    # the structure is the same: no bin beyond 5 combined errors (each error about 7e-5)
    assert np.max(np.abs(z)) < 5
    assert np.max(np.abs(raw)) > 0.03  # the peak (1.8) is lifted by 2% in the raw curve


def test_the_region_frame_merges_equal_volume_shells_by_volume():
    # one shell 5% light, the rest at the mean: alone it is -5%; merged with neighbours of the same
    # volume it is diluted by the number merged (-2.5%, -1%), at the merged shell's middle
    run = made_up_run(0, 0.0)
    middles = 0.5 * (EDGES[1:] + EDGES[:-1])
    dip = int(np.argmin(np.abs(middles - 2.3)))
    dip -= dip % 10  # the first shell of a group of 2 and of 5
    profile = np.ones(50)
    profile[dip] = 0.95
    run["solvent_density_profile"] = profile.tolist()
    largest = split.region_frame([run, run], merges=(1, 2, 5), span=(1.2, 3.5))
    assert largest[1] == pytest.approx((-0.05, middles[dip]), abs=1e-12)
    assert largest[2][0] == pytest.approx(-0.025, abs=1e-12)
    assert largest[5][0] == pytest.approx(-0.01, abs=1e-12)
    assert largest[5][1] == pytest.approx(0.5 * (EDGES[dip] + EDGES[dip + 5]), abs=1e-12)


def test_the_region_frame_on_the_criterion_shells_shares_a_thin_shell_by_volume():
    # 50 equal-volume shells onto 16: one of them 5% light, lying inside criterion shell 8 (its volume
    # fractions 0.50-0.52 inside 0.5-0.5625), dilutes to -5% x 16/50 = -1.6% there; the rest stay at 1
    run = made_up_run(0, 0.0)
    profile = np.ones(50)
    profile[25] = 0.95
    run["solvent_density_profile"] = profile.tolist()
    other = dict(run, solvent_density_profile=(profile + 0.001).tolist())
    deviation, error, middle = split.on_criterion_shells([run, other])
    targets = 3.5 * np.cbrt(np.linspace(0.0, 1.0, 17))
    assert deviation == pytest.approx(-0.016 + 0.0005, abs=1e-12)
    assert error == pytest.approx(0.0005, abs=1e-12)  # std of the two over sqrt(2)
    assert middle == pytest.approx(0.5 * (targets[8] + targets[9]), abs=1e-12)


def test_chance_is_the_normal_for_many_runs_and_the_welch_t_for_few():
    # many runs: each z is normal, P(|z| > 2) = 0.0455 and E z^2 = 1 per bin
    z = np.array([0.5, -2.5, 3.0, 1.0])
    error = np.full(4, 0.01)
    beyond, by_chance, chi2, chi2_by_chance = split.chance(z, error, 10**9, error, 10**9)
    assert (beyond, chi2) == (2, pytest.approx(0.25 + 6.25 + 9.0 + 1.0, abs=1e-12))
    assert by_chance == pytest.approx(4 * 0.0455, abs=2e-4)
    assert chi2_by_chance == pytest.approx(4.0, rel=1e-6)
    # 9 runs each with equal errors: Welch's dof = (2e^2)^2 / (2 e^4 / 8) = 16, so E z^2 = 16/14 per bin;
    # a bin with no error on either side is left out
    beyond, by_chance, chi2, chi2_by_chance = split.chance(np.append(z, 0.0), np.append(error, 0.0), 9,
                                                           np.append(error, 0.0), 9)
    assert chi2_by_chance == pytest.approx(4 * 16 / 14, rel=1e-12)
    assert by_chance == pytest.approx(4 * 2 * stats.t.sf(2.0, 16), rel=1e-12)
