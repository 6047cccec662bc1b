"""The native buffer force and weighted LJ force against NumPy."""

import numpy as np
import openmm
import pytest

from openmm_mpc import LennardJones, SlabGeometry

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from native_helpers import make_context, make_system  # noqa: E402

SIGMA, EPSILON = 0.34, 0.99774
CUTOFF = 2.5 * SIGMA
LJ_BOX = np.array([4.2, 2.1, 2.1])
GEOMETRY = SlabGeometry(1.0, 0.9, center=3.5)  # one buffer wraps through x = 0
# The NumPy sum below has no capped core: put the cap far below any distance the jittered lattice has.
LJ = LennardJones(SIGMA, EPSILON, 39.948, CUTOFF, cap_distance=0.1 * SIGMA)


def forces_energy(context):
    state = context.getState(getForces=True, getEnergy=True)
    return (state.getForces(asNumpy=True).value_in_unit(openmm.unit.kilojoule_per_mole / openmm.unit.nanometer),
            state.getPotentialEnergy().value_in_unit(openmm.unit.kilojoule_per_mole))


# Buffer force ---------------------------------------------------------------------------------

def buffer_setup(n=400, nodes=61, seed=0):
    rng = np.random.default_rng(seed)
    box = np.array([6.0, 2.0, 2.0])
    positions = rng.uniform(-1, 2, (n, 3)) * box
    table = rng.normal(size=nodes) * 5.0
    return box, positions, table


@pytest.mark.parametrize("platform", ["Reference", "CPU"])
def test_buffer_force_is_the_interpolated_table_inside_the_buffer_only(platform):
    box, positions, table = buffer_setup()
    force = native.buffer_force(table, GEOMETRY)
    context, _ = make_context(make_system(np.ones(len(positions)), box, [force]), positions, platform=platform)
    forces, energy = forces_energy(context)
    x = np.mod(positions[:, 0], box[0])
    nodes = np.linspace(0.0, box[0], len(table))
    expected = np.where(GEOMETRY.in_buffer(positions, box), np.interp(x, nodes, table), 0.0)
    assert 0 < np.count_nonzero(expected) < len(expected)
    tolerance = 1e-12 if platform == "Reference" else 1e-5
    assert np.max(np.abs(forces[:, 0] - expected)) <= tolerance * np.max(np.abs(table))
    assert np.all(forces[:, 1:] == 0.0)
    # U = -integral of F: a small displacement of the in-buffer particles changes U by -F dx
    inside = np.nonzero(expected)[0]
    dx = 1e-6
    moved = positions.copy()
    moved[inside, 0] += dx
    context.setPositions(moved)
    _, energy_moved = forces_energy(context)
    assert energy_moved - energy == pytest.approx(-np.sum(expected[inside]) * dx, rel=1e-3, abs=1e-9)


def test_buffer_table_update_in_context():
    box, positions, table = buffer_setup(seed=1)
    force = native.buffer_force(table, GEOMETRY)
    context, _ = make_context(make_system(np.ones(len(positions)), box, [force]), positions)
    before, _ = forces_energy(context)
    native.set_buffer_table(force, 2.0 * table, context)
    after, _ = forces_energy(context)
    np.testing.assert_allclose(after, 2.0 * before, rtol=1e-12, atol=1e-12)


def test_buffer_serialization_round_trip():
    box, positions, table = buffer_setup(seed=2)
    force = native.buffer_force(table, GEOMETRY)
    copy = openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(force))
    assert list(native.as_native(copy).getTable()) == list(table)
    results = []
    for f in (force, copy):
        context, _ = make_context(make_system(np.ones(len(positions)), box, [f]), positions)
        results.append(forces_energy(context))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    assert results[0][1] == results[1][1]


# Weighted LJ ----------------------------------------------------------------------------------

def lj_positions(seed=0, jitter=0.06):
    """A jittered lattice at rho* ~ 0.8 (no close contacts), unwrapped by random box images."""
    rng = np.random.default_rng(seed)
    spacing = (SIGMA**3 / 0.8) ** (1 / 3)
    counts = np.floor(LJ_BOX / spacing).astype(int)
    grid = np.stack(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"), -1).reshape(-1, 3)
    positions = (grid + 0.5) * (LJ_BOX / counts) + rng.uniform(-jitter, jitter, grid.shape)
    return positions + rng.integers(-1, 2, positions.shape) * LJ_BOX


def weighted_lj_numpy(positions, weights, box):
    delta = positions[:, None, :] - positions[None, :, :]
    delta -= box * np.round(delta / box)
    r2 = np.sum(delta**2, axis=2)
    np.fill_diagonal(r2, np.inf)
    inside = r2 < CUTOFF**2
    s6 = np.where(inside, SIGMA**6 / r2**3, 0.0)
    sc6 = (SIGMA / CUTOFF) ** 6
    pair_w = weights[:, None] * weights[None, :] * inside
    energy = 0.5 * np.sum(pair_w * (4 * EPSILON * (s6 * s6 - s6) - 4 * EPSILON * (sc6 * sc6 - sc6)))
    magnitude = np.where(inside, pair_w * 24 * EPSILON * (2 * s6 * s6 - s6) / np.where(inside, r2, 1.0), 0.0)
    forces = np.sum(magnitude[:, :, None] * delta, axis=1)
    virial = 0.5 * np.einsum("ij,ija,ijb->ab", magnitude, delta, delta)
    return forces, energy, virial


@pytest.mark.parametrize("platform, tolerance", [("Reference", 1e-9), ("CPU", 1e-5)])
def test_weighted_lj_with_slab_weights_matches_numpy(platform, tolerance):
    positions = lj_positions()
    weights = GEOMETRY.switching_weight(positions, LJ_BOX)
    assert np.any(weights == 0) and np.any((weights > 0) & (weights < 1)) and np.any(weights == 1)
    force = native.weighted_lj_force(LJ, 0.05, geometry=GEOMETRY, num_threads=2)
    context, _ = make_context(make_system(np.full(len(positions), 39.948), LJ_BOX, [force]), positions,
                              platform=platform, threads=2)
    forces, energy = forces_energy(context)
    expected, expected_energy, expected_virial = weighted_lj_numpy(positions, weights, LJ_BOX)
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(forces - expected)) <= tolerance * scale
    assert energy == pytest.approx(expected_energy, rel=tolerance, abs=tolerance * abs(expected_energy))
    np.testing.assert_array_equal(forces[weights == 0], 0.0)
    virial = np.array(force.getLastVirial(context)).reshape(3, 3)
    assert np.max(np.abs(virial - expected_virial)) <= max(tolerance, 1e-9) * np.max(np.abs(expected_virial))


def test_weighted_lj_per_particle_weights_and_update():
    positions = lj_positions(seed=1)
    rng = np.random.default_rng(4)
    weights = rng.uniform(0, 1, len(positions))
    weights[::3] = 0.0
    force = native.weighted_lj_force(LJ, 0.05, weights=weights)
    context, _ = make_context(make_system(np.full(len(positions), 39.948), LJ_BOX, [force]), positions)
    forces, energy = forces_energy(context)
    expected, expected_energy, _ = weighted_lj_numpy(positions, weights, LJ_BOX)
    assert np.max(np.abs(forces - expected)) <= 1e-9 * np.max(np.abs(expected))
    np.testing.assert_array_equal(forces[weights == 0], 0.0)
    new_weights = weights[::-1].copy()
    native.set_particle_weights(force, new_weights, context)
    forces, energy = forces_energy(context)
    expected, expected_energy, _ = weighted_lj_numpy(positions, new_weights, LJ_BOX)
    assert np.max(np.abs(forces - expected)) <= 1e-9 * np.max(np.abs(expected))
    assert energy == pytest.approx(expected_energy, rel=1e-9)


def test_weighted_lj_serialization_round_trip():
    positions = lj_positions(seed=2)
    force = native.weighted_lj_force(LJ, 0.04, geometry=GEOMETRY)
    copy = openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(force))
    results = []
    for f in (force, copy):
        context, _ = make_context(make_system(np.full(len(positions), 39.948), LJ_BOX, [f]), positions)
        results.append(forces_energy(context))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    assert results[0][1] == results[1][1]
