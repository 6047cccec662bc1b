"""The NumPy SRD collision: conservation laws, the rotation, the random numbers, the probabilities."""

import numpy as np
import pytest
from openmm import unit
from scipy import stats

from openmm_mpc import MBSThermostat, SlabGeometry, SRDCollision
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.backends.reference.collision import assign_cells, collide, grid_shift, random_axes, rotate

BOX = np.array([14.0, 7.0, 7.0])  # 20 × 10 × 10 cells of 0.7 nm
MASS = 39.948
KT = BOLTZMANN * 150.0


def fluid(n_per_cell=7, seed=0, mixed_masses=False):
    rng = np.random.default_rng(seed)
    n = int(n_per_cell * np.prod(BOX / 0.7))
    positions = rng.uniform(0, 1, (n, 3)) * BOX
    masses = rng.uniform(20, 60, n) if mixed_masses else np.full(n, MASS)
    velocities = rng.normal(size=(n, 3)) * np.sqrt(KT / masses)[:, None] + np.array([0.3, -0.1, 0.05])
    return positions, velocities, masses


def per_cell(values, flat, n_cells):
    return np.stack([np.bincount(flat, weights=values[:, k], minlength=n_cells) for k in range(values.shape[1])], 1)


@pytest.mark.parametrize("thermostat", [None, MBSThermostat(150.0)])
def test_momentum_conserved_in_every_cell(thermostat):
    positions, velocities, masses = fluid(mixed_masses=True)
    rule = SRDCollision(0.7, 1, 130 * unit.degree, thermostat)
    new, stats_ = collide(positions, velocities, masses, BOX, rule, 4, 12, weights=np.zeros(len(masses)), kT=KT)
    assert stats_.collided_cells > 1500
    flat, cells, _ = assign_cells(positions, BOX, 0.7, grid_shift(4, 12, 0.7))
    before = per_cell(masses[:, None] * velocities, flat, np.prod(cells))
    after = per_cell(masses[:, None] * new, flat, np.prod(cells))
    scale = np.abs(before).max()
    assert np.abs(after - before).max() / scale < 1e-12


def test_kinetic_energy_conserved_without_thermostat():
    positions, velocities, masses = fluid(mixed_masses=True)
    rule = SRDCollision(0.7, 1, 130 * unit.degree)
    new, _ = collide(positions, velocities, masses, BOX, rule, 4, 12, weights=np.zeros(len(masses)))
    flat, cells, _ = assign_cells(positions, BOX, 0.7, grid_shift(4, 12, 0.7))
    kinetic = lambda v: np.bincount(flat, weights=0.5 * masses * np.sum(v**2, 1), minlength=np.prod(cells))
    assert np.abs(kinetic(new) - kinetic(velocities)).max() / kinetic(velocities).max() < 1e-12
    assert np.max(np.abs(new - velocities)) > 0.1  # the velocities did change


def test_rotate_turns_the_normal_component_by_alpha():
    rng = np.random.default_rng(3)
    vectors = rng.normal(size=(1000, 3))
    axes = random_axes(rng.uniform(size=1000), rng.uniform(size=1000))
    alpha = np.radians(126.5)
    rotated = rotate(vectors, axes, alpha)
    perp = lambda v: v - np.sum(v * axes, 1)[:, None] * axes
    cosine = np.sum(perp(vectors) * perp(rotated), 1) / (np.linalg.norm(perp(vectors), axis=1) * np.linalg.norm(perp(rotated), axis=1))
    assert np.allclose(cosine, np.cos(alpha), rtol=0, atol=1e-12)
    # Sense of rotation: right-handed about the axis.
    sine = np.sum(np.cross(perp(vectors), perp(rotated)) * axes, 1) / np.linalg.norm(perp(vectors), axis=1) ** 2
    assert np.allclose(sine, np.sin(alpha), rtol=0, atol=1e-12)
    assert np.allclose(np.sum(vectors * axes, 1), np.sum(rotated * axes, 1), rtol=0, atol=1e-12)


def test_each_cell_is_rotated_rigidly_by_alpha():
    """From the collision's output alone: the map of relative velocities in a cell is a rotation by α."""
    positions, velocities, masses = fluid(n_per_cell=10)
    alpha = np.radians(100.0)
    rule = SRDCollision(0.7, 1, alpha * unit.radian)
    new, _ = collide(positions, velocities, masses, BOX, rule, 8, 3, weights=np.zeros(len(masses)))
    flat, cells, _ = assign_cells(positions, BOX, 0.7, grid_shift(8, 3, 0.7))
    checked = 0
    for cell in np.nonzero(np.bincount(flat) >= 6)[0][:200]:
        members = flat == cell
        mean_before = np.average(velocities[members], axis=0, weights=masses[members])
        mean_after = np.average(new[members], axis=0, weights=masses[members])
        relative_before = velocities[members] - mean_before
        relative_after = new[members] - mean_after
        rotation = np.linalg.lstsq(relative_before, relative_after, rcond=None)[0].T
        assert np.allclose(rotation @ rotation.T, np.eye(3), rtol=0, atol=1e-9)
        assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-9)
        assert (np.trace(rotation) - 1) / 2 == pytest.approx(np.cos(alpha), abs=1e-9)
        checked += 1
    assert checked == 200


def test_axes_are_uniform_on_the_sphere():
    # For a uniform axis, cos θ is uniform on [−1, 1] and φ uniform on [0, 2π): KS tests, each at
    # a false-alarm rate of 1e-3, on 50,000 axes drawn the way the collision draws them.
    from openmm_mpc.physics.philox import DOMAIN_COLLISION, uniforms
    u = uniforms(17, np.arange(50000, dtype=np.uint64), 5, 0, DOMAIN_COLLISION)
    axes = random_axes(u[0], u[1])
    assert np.allclose(np.linalg.norm(axes, axis=1), 1.0, rtol=0, atol=1e-12)
    assert stats.kstest(axes[:, 2], "uniform", args=(-1, 2)).pvalue > 1e-3
    phi = np.mod(np.arctan2(axes[:, 1], axes[:, 0]), 2 * np.pi)
    assert stats.kstest(phi, "uniform", args=(0, 2 * np.pi)).pvalue > 1e-3
    assert np.abs(axes.mean(0)).max() < 5 / np.sqrt(3 * 50000)


def test_grid_shift_covers_the_whole_cell():
    shifts = np.array([grid_shift(2, index, 0.7) for index in range(4000)]) / 0.7
    assert shifts.min() >= 0.0 and shifts.max() < 1.0
    for axis in range(3):
        assert stats.kstest(shifts[:, axis], "uniform").pvalue > 1e-3
        # 4000 uniform draws: P(no draw within 0.005 of an end) = 0.995^4000 ≈ 2e-9.
        assert shifts[:, axis].min() < 0.005 and shifts[:, axis].max() > 0.995


@pytest.mark.parametrize("weight", [0.25, 0.6, 0.9])
def test_fraction_of_colliding_cells_in_a_band_of_constant_w(weight):
    positions, velocities, masses = fluid(n_per_cell=8)
    weights = np.full(len(masses), weight)
    rule = SRDCollision(0.7, 1, 130 * unit.degree)
    collided = candidates = 0
    for index in range(10):
        _, result = collide(positions, velocities, masses, BOX, rule, 21, index, weights=weights)
        collided += result.collided_cells
        candidates += result.candidate_cells
    expected = 1 - weight
    sigma = np.sqrt(expected * (1 - expected) / candidates)
    assert abs(collided / candidates - expected) < 4 * sigma


def test_position_mode_uses_w_at_the_cell_centre_of_mass():
    """Cells deep in the LJ slab never collide, cells in the MPC region always do."""
    positions, velocities, masses = fluid()
    geometry = SlabGeometry(4.2, 1.4).placed(BOX)
    rule = SRDCollision(0.7, 1, 130 * unit.degree)
    new, _ = collide(positions, velocities, masses, BOX, rule, 1, 1, geometry=geometry)
    distance = geometry.distance_from_center(positions[:, 0], BOX[0])
    changed = np.any(new != velocities, axis=1)
    assert not changed[distance < 2.1 - 0.7].any()  # a cell reaching into w = 1 only: P = 0
    mpc = distance > 2.1 + 1.4 + 0.7
    assert changed[mpc].mean() > 0.99  # all but particles alone in their cell


def test_thermostat_gives_canonical_cell_kinetic_energy():
    """After an MBS collision the relative kinetic energy of a cell with N_c particles has mean 3(N_c−1)/2 kT."""
    positions, velocities, masses = fluid(n_per_cell=7)
    velocities *= 1.7  # start far too hot: the thermostat must not care
    rule = SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0))
    new, _ = collide(positions, velocities, masses, BOX, rule, 6, 2, weights=np.zeros(len(masses)), kT=KT)
    flat, cells, _ = assign_cells(positions, BOX, 0.7, grid_shift(6, 2, 0.7))
    n_cells = np.prod(cells)
    counts = np.bincount(flat, minlength=n_cells)
    mass = np.bincount(flat, weights=masses, minlength=n_cells)
    momentum = per_cell(masses[:, None] * new, flat, n_cells)
    total = np.bincount(flat, weights=0.5 * masses * np.sum(new**2, 1), minlength=n_cells)
    relative = total - 0.5 * np.sum(momentum**2, 1) / np.maximum(mass, 1e-300)
    occupied = counts >= 2
    dof = 3 * (counts[occupied] - 1)
    ratio = relative[occupied].sum() / (0.5 * dof.sum() * KT)
    # Sum of Gamma(dof/2) variates: relative standard error sqrt(2/Σdof) ≈ 0.2%; allow 5 of them.
    assert abs(ratio - 1) < 5 * np.sqrt(2.0 / dof.sum())


def test_buffer_cell_thermostat_rescales_without_rotating_and_spares_the_lj_region():
    """With buffer_cells, non-colliding cells with 0 < P < 1 are rescaled (momentum kept, no rotation);
    cells with P = 0 (w = 1) are untouched; the relative kinetic energy of all touched cells is canonical."""
    positions, velocities, masses = fluid(n_per_cell=8)
    geometry = SlabGeometry(2.8, 4.2).placed(BOX)
    plain = SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0))
    buffered = SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0, buffer_cells=True))
    with_plain, stats_plain = collide(positions, velocities, masses, BOX, plain, 3, 4, geometry=geometry, kT=KT)
    with_buffer, stats_buffer = collide(positions, velocities, masses, BOX, buffered, 3, 4, geometry=geometry, kT=KT)
    assert stats_plain.collided_cells == stats_buffer.collided_cells  # the collisions themselves are unchanged
    changed_plain = np.any(with_plain != velocities, axis=1)
    assert np.array_equal(with_buffer[changed_plain], with_plain[changed_plain])
    extra = np.any(with_buffer != velocities, axis=1) & ~changed_plain
    assert extra.sum() > 100  # non-colliding buffer cells were thermostatted
    flat, cells, _ = assign_cells(positions, BOX, 0.7, grid_shift(3, 4, 0.7))
    n_cells = np.prod(cells)
    before = per_cell(masses[:, None] * velocities, flat, n_cells)
    after = per_cell(masses[:, None] * with_buffer, flat, n_cells)
    assert np.abs(after - before).max() / np.abs(before).max() < 1e-12
    # In a rescaled-only cell each relative velocity keeps its direction.
    cell = flat[np.nonzero(extra)[0][0]]
    members = flat == cell
    mean = np.average(velocities[members], axis=0, weights=masses[members])
    rel_before, rel_after = velocities[members] - mean, with_buffer[members] - mean
    ratio = rel_after / rel_before
    assert np.allclose(ratio, ratio[0, 0], rtol=1e-9)
    distance = geometry.distance_from_center(positions[:, 0], BOX[0])
    assert not np.any(with_buffer[distance < 1.4 - 0.7] != velocities[distance < 1.4 - 0.7])


def test_atomistic_cell_thermostat_rescales_the_lj_region_without_rotating():
    """With atomistic_cells, the cells with P = 0 (here all: w = 1 everywhere) are rescaled, not
    rotated: each cell's momentum is kept, each relative velocity keeps its direction, and the
    relative kinetic energy becomes canonical (started 1.7² too hot); no cell collides."""
    positions, velocities, masses = fluid(n_per_cell=7)
    velocities *= 1.7
    rule = SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0, atomistic_cells=True))
    new, collision_stats = collide(positions, velocities, masses, BOX, rule, 6, 2, weights=np.ones(len(masses)), kT=KT)
    assert collision_stats.collided_cells == 0 and collision_stats.candidate_cells == 0
    flat, cells, _ = assign_cells(positions, BOX, 0.7, grid_shift(6, 2, 0.7))
    n_cells = np.prod(cells)
    counts = np.bincount(flat, minlength=n_cells)
    mass = np.bincount(flat, weights=masses, minlength=n_cells)
    before = per_cell(masses[:, None] * velocities, flat, n_cells)
    after = per_cell(masses[:, None] * new, flat, n_cells)
    assert np.abs(after - before).max() / np.abs(before).max() < 1e-12
    mean = before / np.maximum(mass, 1e-300)[:, None]
    rel_before, rel_after = velocities - mean[flat], new - mean[flat]
    shared = counts[flat] >= 2  # a lone particle is its cell's centre of mass: nothing to rescale
    scale = np.sum(rel_after * rel_before, 1)[shared] / np.sum(rel_before**2, 1)[shared]
    assert np.allclose(rel_after[shared], scale[:, None] * rel_before[shared], rtol=1e-9, atol=1e-12)
    per_cell_scale = np.bincount(flat[shared], weights=scale, minlength=n_cells) / np.maximum(
        np.bincount(flat[shared], minlength=n_cells), 1)
    assert np.allclose(scale, per_cell_scale[flat[shared]], rtol=1e-9) and np.all(scale > 0)
    relative = 0.5 * np.bincount(flat, weights=masses * np.sum(rel_after**2, 1), minlength=n_cells)
    dof = 3 * (counts[counts >= 2] - 1)
    ratio = relative[counts >= 2].sum() / (0.5 * dof.sum() * KT)
    assert abs(ratio - 1) < 5 * np.sqrt(2.0 / dof.sum())  # as in the canonical-energy test above
    # Without the option the same LJ-region fluid is left alone.
    untouched, _ = collide(positions, velocities, masses, BOX, SRDCollision(0.7, 1, 130 * unit.degree,
                           MBSThermostat(150.0, buffer_cells=True)), 6, 2, weights=np.ones(len(masses)), kT=KT)
    np.testing.assert_array_equal(untouched, velocities)


def test_thermostat_passes_are_validated_with_named_errors():
    with pytest.raises(ValueError, match="passes_between_collisions: must be a non-negative integer"):
        MBSThermostat(150.0, buffer_cells=True, passes_between_collisions=-1)
    with pytest.raises(ValueError, match="passes_between_collisions: the passes rescale"):
        MBSThermostat(150.0, passes_between_collisions=2)
    with pytest.raises(ValueError, match="thermostat.passes_between_collisions: must be below the collision interval"):
        SRDCollision(0.7, 3, 2.0, MBSThermostat(150.0, buffer_cells=True, passes_between_collisions=3))
    rule = SRDCollision(0.7, 30, 2.0, MBSThermostat(150.0, buffer_cells=True, passes_between_collisions=2))
    assert SRDCollision.from_dict(rule.to_dict()) == rule
    assert rule.to_dict()["thermostat"]["passes_between_collisions"] == 2
    assert [s for s in range(61) if rule.is_thermostat_pass(s)] == [10, 20, 40, 50]
    # A pass is asked of a collision whose thermostat has no passes: refused (nothing is due).
    with pytest.raises(ValueError, match="thermostat_pass"):
        collide(np.zeros((2, 3)), np.zeros((2, 3)), np.ones(2), BOX, SRDCollision(0.7, 30, 2.0, MBSThermostat(150.0)),
                1, 1, weights=np.zeros(2), kT=KT, thermostat_pass=True)


def test_replace_copies_and_validates():
    rule = SRDCollision(0.7, 30, 126.5 * unit.degree, MBSThermostat(150.0, buffer_cells=True))
    changed = rule.replace(thermostat=rule.thermostat.replace(passes_between_collisions=2), collision_interval=20)
    assert changed.collision_interval == 20 and changed.thermostat.passes_between_collisions == 2
    assert changed.rotation_angle == rule.rotation_angle and changed.cell_size == rule.cell_size
    assert rule.thermostat.passes_between_collisions == 0  # the original is unchanged
    with pytest.raises(ValueError, match="passes_between_collisions: must be below"):
        changed.replace(collision_interval=2)
    with pytest.raises(TypeError, match="unknown fields"):
        rule.replace(angle=1.0)
    with pytest.raises(TypeError, match="unknown fields"):
        rule.thermostat.replace(T=1.0)
