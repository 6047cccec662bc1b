"""Tests that pin down three details of the NumPy (reference) definition that an earlier suite let
through (issue #12): the MBS thermostat's Gamma draw, the collision probability at the cell's centre
of mass, and the cos² switching function. None of them needs the native plugin, so none can skip.
"""

import numpy as np
import pytest
from openmm import unit
from scipy import stats

from openmm_mpc.physics.geometry import points_along_x
from openmm_mpc import MBSThermostat, SlabGeometry, SRDCollision
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.backends.reference.collision import assign_cells, collide, grid_shift
from openmm_mpc.physics.switching import CosSquaredSwitching

KT = BOLTZMANN * 150.0
MASS = 39.948
EPS = np.finfo(float).eps


# (a) The thermostat redraws each cell's relative kinetic energy from Gamma(3(N_c − 1)/2, k_B T) ---------

def test_thermostat_cell_energies_follow_the_gamma_distribution_not_only_its_mean():
    """After a thermostatted collision, K_c / k_B T of a cell with N_c particles is one Gamma(k_c, 1)
    variate, k_c = 3(N_c − 1)/2. Cells have different N_c, so each K_c is mapped through its own CDF
    (probability integral transform): the values u_c must be uniform on (0, 1).

    A thermostat that sets every cell to its mean k_c k_B T (or draws the wrong shape) passes a test
    of the mean but not this one: with the mean, u_c = F_k(k) ≈ 0.5–0.55 for every cell, a KS
    distance ≈ 0.5."""
    box = np.array([9.8, 9.8, 9.8])  # 14³ = 2744 cells of 0.7 nm
    rng = np.random.default_rng(41)
    n = int(7 * np.prod(box / 0.7))
    positions = rng.uniform(0, 1, (n, 3)) * box
    masses = rng.uniform(20, 60, n)  # unequal masses: the energy is mass-weighted
    velocities = 1.7 * rng.normal(size=(n, 3)) * np.sqrt(KT / masses)[:, None]  # far too hot on purpose
    rule = SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0))
    seed, index = 6, 5
    new, result = collide(positions, velocities, masses, box, rule, seed, index, weights=np.zeros(n), kT=KT)
    flat, cells, _ = assign_cells(positions, box, 0.7, grid_shift(seed, index, 0.7))
    n_cells = int(np.prod(cells))
    counts = np.bincount(flat, minlength=n_cells)
    cell_mass = np.bincount(flat, weights=masses, minlength=n_cells)
    momentum = np.stack([np.bincount(flat, weights=masses * new[:, k], minlength=n_cells) for k in range(3)], 1)
    total = np.bincount(flat, weights=0.5 * masses * np.sum(new**2, 1), minlength=n_cells)
    used = counts >= 2
    assert result.collided_cells == used.sum() > 2500
    relative = (total - 0.5 * np.sum(momentum**2, 1) / np.maximum(cell_mass, 1e-300))[used] / KT
    shape = 1.5 * (counts[used] - 1)
    u = stats.gamma.cdf(relative, shape)
    # KS distance against U(0, 1): the 0.1% critical value is 1.95/√n (n ≈ 2700: 0.037), i.e. a
    # correct implementation fails this for one seed in a thousand. The mutant's distance is ~0.5.
    distance = stats.kstest(u, "uniform").statistic
    assert distance < 1.95 / np.sqrt(u.size)
    # The spread itself: Σ (K/kT − k)² / Σ k estimates Var/mean = 1 for Gamma(k, 1); each term has
    # variance E(x−k)⁴ − k² = 2k² + 6k, so the standard error of the ratio is √Σ(2k² + 6k) / Σk
    # (≈ 0.035 here). Allow 5 of them. The mean-only mutant gives 0.
    spread = np.sum((relative - shape) ** 2) / shape.sum()
    error = np.sqrt(np.sum(2 * shape**2 + 6 * shape)) / shape.sum()
    assert abs(spread - 1) < 5 * error


# (b) A cell's collision probability is 1 − w at its centre of mass, not at its geometric centre -----------

def test_collision_probability_uses_w_at_the_centre_of_mass_not_at_the_cell_centre():
    """Tight clusters of 5 particles (0.004 nm across) at x0 just inside the atomistic edge of a buffer.
    Whatever the random grid shift, a cluster's cell has its centre of mass at x0, so it collides with
    P = 1 − w(x0) = sin²(π ξ0 / 2) at every collision index. The cell's geometric centre, in contrast,
    lies anywhere in x0 ± a/2 and is mostly in the slab (w = 1), where the same cell could never collide.

    Counted over 36 clusters × 200 collision indices (7200 Bernoulli trials), the collided fraction must
    be within 4 binomial standard errors of 1 − w(x0); the prediction of the geometric-centre rule,
    computed here from the same grid shifts, is > 10 standard errors away (checked below, so the test
    keeps its power if the numbers are changed)."""
    box = np.array([9.8, 4.2, 4.2])  # 14 × 6 × 6 cells
    a = 0.7
    geometry = SlabGeometry(2.1, 0.7, center=4.9)  # buffer as wide as one cell: from x = 5.95 to 6.65
    xi0 = 0.25
    x0 = 4.9 + 1.05 + xi0 * 0.7
    p_true = 1.0 - geometry.switching_weight(points_along_x([x0]), box)[0]
    assert p_true == pytest.approx(np.sin(np.pi * xi0 / 2) ** 2, rel=1e-12)  # 0.146
    rng = np.random.default_rng(5)
    centres = np.array([(x0, (j + 0.5) * a, (k + 0.5) * a) for j in range(6) for k in range(6)])
    positions = np.repeat(centres, 5, axis=0) + rng.uniform(-0.002, 0.002, (centres.shape[0] * 5, 3))
    n = positions.shape[0]
    masses = np.full(n, MASS)
    velocities = rng.normal(size=(n, 3)) * np.sqrt(KT / MASS)
    rule = SRDCollision(a, 1, 130 * unit.degree)
    seed, indices = 9, range(1, 201)
    collided = 0
    p_geometric_centre = 0.0
    for index in indices:
        _, result = collide(positions, velocities, masses, box, rule, seed, index, geometry=geometry)
        collided += result.collided_cells
        # What a rule taking w at the cell's geometric centre would give for each cluster's cell.
        shift = grid_shift(seed, index, a)[0]
        centre = (np.floor((x0 + shift) / a) + 0.5) * a - shift
        p_geometric_centre += centres.shape[0] * (1.0 - geometry.switching_weight(points_along_x([centre]), box)[0])
    trials = centres.shape[0] * len(indices)
    sigma = np.sqrt(p_true * (1 - p_true) / trials)  # ≈ 0.0042
    assert abs(collided / trials - p_true) < 4 * sigma
    assert abs(p_geometric_centre / trials - p_true) > 10 * sigma  # ≈ 0.26 vs 0.146: the rules differ


# (c) The switching function is cos², not cos ------------------------------------------------------------

def test_cos_squared_switching_at_known_depths():
    """cos²(π ξ / 2) at depths where it has exact values: 1, 3/4, 1/2, 1/4, 0 (cos would give 1, 0.866,
    0.707, 0.5, 0). Tolerance 4 ε: one cos and one square, each within an ulp of its exact value."""
    weight = CosSquaredSwitching().weight
    depth = np.array([0.0, 1 / 3, 0.5, 2 / 3, 1.0])
    expected = np.array([1.0, 0.75, 0.5, 0.25, 0.0])
    np.testing.assert_allclose(weight(depth), expected, rtol=0, atol=4 * EPS)
    assert weight(np.array([1.0]))[0] == 0.0  # exactly zero on the MPC side (not cos²(π/2) = 3.7e-33)
    np.testing.assert_array_equal(weight(np.array([-0.3, 1.2])), [1.0, 0.0])  # clipped outside [0, 1]
    # The mean over the layer, ∫₀¹ cos²(πξ/2) dξ = 1/2 (for cos it would be 2/π = 0.637): midpoint rule
    # with 10⁴ points, error ≤ (π/2)²·2/(24·10⁸) ≈ 2e-9 (the integrand's second derivative is ≤ π²/2).
    grid = (np.arange(10000) + 0.5) / 10000
    assert weight(grid).mean() == pytest.approx(0.5, abs=1e-8)


def test_slab_geometry_weights_at_known_positions():
    """Slab of 2 nm centred at 5 nm in a 10 nm box, 1.2 nm buffers: w = 1 for |x − 5| < 1, then
    cos²(π (|x − 5| − 1) / 2.4), 0 beyond 2.2 nm; periodic in x."""
    geometry = SlabGeometry(2.0, 1.2, center=5.0)
    box = (10.0, 3.0, 3.0)
    x = np.array([5.0, 5.9, 6.4, 3.6, 6.6, 3.2, 7.2, 8.0, 0.5, 16.4, -3.6])
    expected = np.array([1.0, 1.0, 0.75, 0.75, 0.5, 0.25, 0.0, 0.0, 0.0, 0.75, 0.75])
    # The depth (|x − 5| − 1)/1.2 is rounded (a few ε of 1), and w' ≤ π/2: 1e-14 is > 10× that.
    np.testing.assert_allclose(geometry.switching_weight(points_along_x(x), box), expected, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(geometry.in_buffer(points_along_x(x), box),
                                  [False, False, True, True, True, True, False, False, False, True, True])
