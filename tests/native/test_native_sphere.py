"""The native forces with a SphereGeometry: the collision against NumPy, the weighted LJ against a
pair sum, the radial buffer force against the table and the reference backend, XML, a coupled run."""

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import MBSThermostat, SphereGeometry, SRDCollision, build_model
from openmm_mpc._units import kinetic_temperature
from openmm_mpc.backends.reference.collision import collide
from openmm_mpc.backends.native.backend import NativeBufferForce
from openmm_mpc.backends.reference.forces import BufferForce as ReferenceBufferForce
from openmm_mpc.scene.parts import LennardJones

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from conftest import make_scene  # noqa: E402
from native_helpers import KT, fluid, make_context, make_system  # noqa: E402

BOX = np.array([4.9, 4.9, 4.9])  # 7 × 7 × 7 cells of 0.7 nm
SEED = 2**40 + 12345
# Centred off the middle so that the shell wraps through the faces x = 0 and z = L.
SPHERE = SphereGeometry(0.7, 0.9, center=(0.8, 2.45, 4.2))
#: Where the thermostat rescales, native and NumPy agree to a few ulps (test_native_collision.ULPS).
ULPS = 8 * np.finfo(float).eps


@pytest.mark.parametrize("thermostat", [False, True])
def test_collision_matches_numpy(thermostat):
    """P = 1 − w(r_cm): the cells' centres of mass in 3-D, the same rounding in C++ as in NumPy, so
    the same cells collide; velocities bit for bit without a thermostat, to ULPS with one."""
    positions, velocities, masses = fluid(BOX, mixed_masses=True, spread=2.0)  # unwrapped positions
    rule = SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0, buffer_cells=True) if thermostat else None)
    force = native.collision_force(rule, SEED, geometry=SPHERE)
    assert force.usesSphereGeometry() and force.usesGeometry() and not force.usesSlabGeometry()
    for collision_index in (1, 77, 2**32 + 5):
        expected, ref = collide(positions, velocities, masses, BOX, rule, SEED, collision_index, geometry=SPHERE,
                                kT=KT)
        got, stats = native.collide(force, positions, velocities, masses, BOX, collision_index)
        assert 0 < ref.candidate_cells < ref.occupied_cells  # the core's cells (P = 0) stay out
        assert stats == {"occupied_cells": ref.occupied_cells, "candidate_cells": ref.candidate_cells,
                         "collided_cells": ref.collided_cells, "collided_particles": ref.collided_particles}
        if thermostat:
            assert np.max(np.abs(got - expected)) <= ULPS * np.max(np.abs(expected))
        else:
            np.testing.assert_array_equal(got, expected)


def test_weighted_lj_equals_a_pair_sum_of_w_i_w_j_f_ij():
    lj = LennardJones.argon()
    rng = np.random.default_rng(4)
    positions = rng.uniform(size=(1500, 3)) * BOX
    w = SPHERE.switching_weight(positions, BOX)
    assert np.sum(w == 1.0) > 10 and np.sum((w > 0) & (w < 1)) > 100
    # Keep the pairs outside the capped core: drop particles closer than 0.9 σ to an earlier one.
    delta = positions[:, None, :] - positions[None, :, :]
    delta -= BOX * np.round(delta / BOX)
    r = np.linalg.norm(delta, axis=2)
    keep = ~np.any(np.tril(r < 0.9 * lj.sigma, -1), axis=1)
    positions, w, delta, r = positions[keep], w[keep], delta[keep][:, keep], r[keep][:, keep]
    force = native.weighted_lj_force(lj, 0.1, geometry=SPHERE)
    context, _ = make_context(make_system(np.full(len(w), 39.948), BOX, [force]), positions)
    state = context.getState(getForces=True, getEnergy=True)
    got = state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = (r < lj.cutoff) & (r > 0)
        s6 = np.where(inside, (lj.sigma / r) ** 6, 0.0)
        ww = w[:, None] * w[None, :]
        shift = 4 * lj.epsilon * ((lj.sigma / lj.cutoff) ** 12 - (lj.sigma / lj.cutoff) ** 6)
        energy = 0.5 * np.sum(np.where(inside, ww * (4 * lj.epsilon * (s6 * s6 - s6) - shift), 0.0))
        magnitude = np.where(inside, ww * 24 * lj.epsilon * (2 * s6 * s6 - s6) / r**2, 0.0)
    expected = np.sum(magnitude[:, :, None] * delta, axis=1)
    # The two sums differ only in order and in how r⁻⁶ is formed: 1e-10 of the rms force.
    scale = np.sqrt(np.mean(expected**2))
    assert np.max(np.abs(got - expected)) <= 1e-10 * scale
    assert state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole) == pytest.approx(energy, rel=1e-10)


def test_radial_buffer_force_matches_the_table_and_the_reference_backend():
    """F(r) r̂ in the shell only, −dU/dr = F, and the same forces and energy as the reference
    CustomCompoundBondForce (both evaluate the same interpolant in double precision)."""
    geometry = SPHERE
    table_r = np.linspace(0.0, 2.45, 8)
    table_f = np.array([9.0, -3.0, 4.0, 12.0, -6.0, 2.0, 5.0, 1.0])
    direction = np.array([-2.0, 1.0, 2.0]) / 3.0
    radii = np.array([0.3, 0.69, 0.75, 1.0, 1.15, 1.4, 1.59, 1.61, 2.2])
    positions = np.mod(np.asarray(geometry.center) + np.outer(radii, direction), BOX)
    results = []
    for make in (lambda: NativeBufferForce(geometry, BOX), lambda: ReferenceBufferForce(geometry, BOX, len(radii))):
        buffer = make()
        buffer.set_table(table_r, table_f)
        context, _ = make_context(make_system(np.ones(len(radii)), BOX, [buffer.force]), positions)
        state = context.getState(getForces=True, getEnergy=True)
        results.append((state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer),
                        state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole), buffer, context))
    (forces, energy, buffer, context), (ref_forces, ref_energy, _, _) = results
    in_shell = (radii > 0.7) & (radii < 1.6)
    expected = np.where(in_shell, buffer.force_on(radii), 0.0)[:, None] * direction
    np.testing.assert_allclose(forces, expected, rtol=0, atol=1e-12 * 12.0)  # 1e-12 of max|F|
    assert np.all(forces[~in_shell] == 0.0)
    np.testing.assert_allclose(forces, ref_forces, rtol=0, atol=1e-12 * 12.0)
    assert energy == pytest.approx(ref_energy, abs=1e-10 * 12.0 * len(radii))
    dr = 1e-5  # away from the samples (0.35 nm apart) U is quadratic: the central difference is exact but for rounding
    for r in (1.0, 1.15):
        moved = positions.copy()
        energies = []
        for sign in (1, -1):
            moved[0] = np.mod(np.asarray(geometry.center) + (r + sign * dr) * direction, BOX)
            context.setPositions(moved)
            energies.append(context.getState(getEnergy=True).getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole))
        assert -(energies[0] - energies[1]) / (2 * dr) == pytest.approx(float(buffer.force_on(r)), abs=1e-6)


def test_the_sphere_survives_xml():
    force = native.collision_force(SRDCollision(0.7, 30, 130 * unit.degree), 3, geometry=SPHERE)
    copy = native.as_native(openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(force)))
    assert copy.usesSphereGeometry() and list(copy.getSphereCenter()) == list(SPHERE.center)
    assert (copy.getAtomisticRadius(), copy.getBufferWidth()) == (0.7, 0.9)
    buffer = native.buffer_force(np.arange(5.0), SPHERE)
    copy = native.as_native(openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(buffer)))
    assert copy.usesSphereGeometry() and list(copy.getSphereCenter()) == list(SPHERE.center)


def test_coupled_sphere_run_conserves_momentum_and_keeps_the_temperature():
    """The native model of the coupled sphere (4.9 nm cube, R = 0.7 nm, 0.9 nm shell, ~2400
    particles), 300 steps = 10 collisions with the MBS thermostat at 150 K: momentum stays at
    rounding (pair forces, collisions and the momentum removal conserve it; 1e-9 of Σ m|v|), and
    the kinetic temperature within ±5% = 3 of its standard deviations T sqrt(2/(3N)) ≈ 1.7%."""
    scene = make_scene(box=tuple(BOX)).replace(geometry=SphereGeometry(0.7, 0.9), backend="native", threads=2)
    model = build_model(scene)
    # The buffer's momentum is removed by the streaming integrator at collisions (the default) or a CMMotionRemover.
    assert model.backend == "native" and model.streaming and model.integrator().getMomentumRemoval()
    simulation = model.create_simulation()
    temperatures = []
    for _ in range(10):
        simulation.step(30)
        state = simulation.context.getState(getVelocities=True)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        temperatures.append(kinetic_temperature(velocities, model.masses))
    momentum = np.sum(model.masses[:, None] * velocities, axis=0)
    assert np.abs(momentum).max() <= 1e-9 * np.sum(model.masses * np.linalg.norm(velocities, axis=1))
    assert np.all(np.abs(np.array(temperatures) / 150.0 - 1) < 0.05), temperatures
