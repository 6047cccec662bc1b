"""The native SRD collision against the NumPy definition (openmm_mpc.backends.reference.collision.collide)."""

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc.physics.geometry import points_along_x
from openmm_mpc import MBSThermostat, SlabGeometry, SRDCollision
from openmm_mpc.backends.reference.collision import assign_cells, collide, grid_shift

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from native_helpers import (KT, assert_collision_restart_continues_exactly, fluid, make_context, make_system,  # noqa: E402
                            state_arrays)

BOX = np.array([9.8, 4.2, 4.2])  # 14 x 6 x 6 cells of 0.7 nm
SEED = 2**40 + 987654321
GEOMETRY = SlabGeometry(2.1, 1.4, center=4.0)  # buffers wrap nowhere; MPC region on both sides


#: Where the thermostat rescales, the native kernel and NumPy agree to a few ulps, not bit for bit: the
#: Gamma draw (log, sqrt in Marsaglia–Tsang) and the scale √(K_target/K) go through the C++ and NumPy
#: math libraries, each within an ulp or two, and v = v_cm + s·(v − v_cm) adds ~2 more roundings of
#: |v|. Measured: at most 1.1e-16 = 0.5 ε of max|v|. Allowed: 8 ε of max|v|. Without a thermostat
#: (rotation only: +, ×, cos, sin of the same uniforms in the same order) they are bit for bit equal.
ULPS = 8 * np.finfo(float).eps


def assert_collision_equal(got, expected, thermostat):
    if thermostat:
        assert np.max(np.abs(got - expected)) <= ULPS * np.max(np.abs(expected))
    else:
        np.testing.assert_array_equal(got, expected)


def in_context_tolerance(x, v, dt=0.002):
    """Verlet in a Context returns v = (x_new − x)/Δt, which rounds by ~ε max|x|/Δt (≈ 1e-12 nm/ps here),
    on top of the collision's own ULPS · max|v|: allowed 8 ε max|x|/Δt + ULPS max|v|."""
    return 8 * np.finfo(float).eps * np.max(np.abs(x)) / dt + ULPS * np.max(np.abs(v))


def per_particle_weights(n, seed=3):
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0, 1, n)
    weights[: n // 4] = 0.0
    weights[n // 4: n // 2] = 1.0
    return weights


def rule(thermostat):
    return SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0) if thermostat else None)


def source(mode, n):
    return {"geometry": GEOMETRY} if mode == "geometry" else {"weights": per_particle_weights(n)}


@pytest.mark.parametrize("thermostat", [False, True])
@pytest.mark.parametrize("mode", ["geometry", "weights"])
def test_matches_numpy_collision(mode, thermostat):
    positions, velocities, masses = fluid(BOX, mixed_masses=True, spread=2.0)  # unwrapped positions
    kw = source(mode, len(masses))
    for collision_index in (1, 77, 2**32 + 5):
        expected, ref_stats = collide(positions, velocities, masses, BOX, rule(thermostat), SEED, collision_index,
                                      kT=KT, **kw)
        force = native.collision_force(rule(thermostat), SEED, **kw)
        got, stats = native.collide(force, positions, velocities, masses, BOX, collision_index)
        assert ref_stats.collided_cells > 100
        assert stats == {"occupied_cells": ref_stats.occupied_cells, "candidate_cells": ref_stats.candidate_cells,
                         "collided_cells": ref_stats.collided_cells, "collided_particles": ref_stats.collided_particles}
        assert_collision_equal(got, expected, thermostat)


@pytest.mark.parametrize("mode", ["geometry", "weights"])
def test_identical_across_thread_counts(mode):
    positions, velocities, masses = fluid(BOX, seed=5)
    force = native.collision_force(rule(True), SEED, **source(mode, len(masses)))
    results = [native.collide(force, positions, velocities, masses, BOX, 9, num_threads=t)[0] for t in (1, 2, 3, 8)]
    for other in results[1:]:
        np.testing.assert_array_equal(other, results[0])
    assert not np.array_equal(results[0], velocities)


@pytest.mark.parametrize("thermostat", [False, True])
def test_momentum_conserved_per_cell(thermostat):
    positions, velocities, masses = fluid(BOX, mixed_masses=True, seed=7)
    force = native.collision_force(rule(thermostat), SEED, weights=np.zeros(len(masses)))
    new, stats = native.collide(force, positions, velocities, masses, BOX, 3)
    assert stats["collided_cells"] > 0.9 * stats["candidate_cells"] > 0
    flat, cells, _ = assign_cells(positions, BOX, 0.7, grid_shift(SEED, 3, 0.7))
    n_cells = int(np.prod(cells))
    for k in range(3):
        before = np.bincount(flat, masses * velocities[:, k], n_cells)
        after = np.bincount(flat, masses * new[:, k], n_cells)
        assert np.max(np.abs(after - before)) < 1e-12 * np.max(np.abs(before))
    if not thermostat:  # a rotation keeps the kinetic energy of every cell
        ke_before = np.bincount(flat, masses * np.sum(velocities**2, 1), n_cells)
        ke_after = np.bincount(flat, masses * np.sum(new**2, 1), n_cells)
        assert np.max(np.abs(ke_after - ke_before)) < 1e-11 * np.max(ke_before)


def test_cells_with_zero_probability_are_skipped():
    positions, velocities, masses = fluid(BOX, seed=11)
    force = native.collision_force(rule(False), SEED, weights=np.ones(len(masses)))
    new, stats = native.collide(force, positions, velocities, masses, BOX, 1)
    assert stats["candidate_cells"] == 0 and stats["collided_cells"] == 0
    np.testing.assert_array_equal(new, velocities)


@pytest.mark.parametrize("platform", ["Reference", "CPU"])
@pytest.mark.parametrize("mode", ["geometry", "weights"])
def test_collisions_in_context_at_the_right_steps(platform, mode):
    positions, velocities, masses = fluid(BOX, n_per_cell=5, seed=13)
    interval = 3
    srd = SRDCollision(0.7, interval, 120 * unit.degree, MBSThermostat(150.0))
    kw = source(mode, len(masses))
    force = native.collision_force(srd, SEED, **kw)
    system = make_system(masses, BOX, [force])
    context, integrator = make_context(system, positions, velocities, platform=platform, threads=2)
    assert force.getLastCollisionStats(context)[0] == -1
    v_prev = velocities
    for step in range(1, 3 * interval + 1):
        x_before, v_before = state_arrays(context)
        integrator.step(1)
        _, v_after = state_arrays(context)
        step_count = step - 1  # updateContextState runs at the start of the step, before the count increases
        if step_count > 0 and step_count % interval == 0:
            expected, ref_stats = collide(x_before, v_before, masses, BOX, srd, SEED, step_count // interval, kT=KT,
                                          **kw)
            assert np.max(np.abs(v_after - expected)) <= in_context_tolerance(x_before, expected)
            last = force.getLastCollisionStats(context)
            assert last == [step_count // interval, ref_stats.occupied_cells, ref_stats.candidate_cells,
                            ref_stats.collided_cells, ref_stats.collided_particles]
        else:
            # no forces: Verlet keeps the velocities, up to its (x_new - x)/dt velocity rounding
            assert np.max(np.abs(v_after - v_before)) <= in_context_tolerance(x_before, v_before)
        v_prev = v_after
    assert not np.array_equal(v_prev, velocities)


def test_weights_update_in_context():
    positions, velocities, masses = fluid(BOX, n_per_cell=5, seed=17)
    force = native.collision_force(SRDCollision(0.7, 1, 2.0), SEED, weights=np.ones(len(masses)))
    system = make_system(masses, BOX, [force])
    context, integrator = make_context(system, positions, velocities)
    integrator.step(2)  # collision 1 at the start of step 2: all w = 1, nothing collides
    assert force.getLastCollisionStats(context)[3] == 0
    native.set_particle_weights(force, np.zeros(len(masses)), context)
    integrator.step(1)
    assert force.getLastCollisionStats(context)[3] > 0


def test_step_count_restart_continues_the_stream():
    positions, velocities, masses = fluid(BOX, n_per_cell=5, seed=19)
    srd = SRDCollision(0.7, 2, 130 * unit.degree)
    force = native.collision_force(srd, SEED, geometry=GEOMETRY)
    context, integrator = make_context(make_system(masses, BOX, [force]), positions, velocities)
    context.setStepCount(40)  # a restart at step 40: the next step performs collision 20
    integrator.step(1)
    _, v_after = state_arrays(context)
    expected, _ = collide(positions, velocities, masses, BOX, srd, SEED, 20, geometry=GEOMETRY)
    assert np.max(np.abs(v_after - expected)) <= in_context_tolerance(positions, expected)


def test_deserialized_force_collides_identically():
    positions, velocities, masses = fluid(BOX, n_per_cell=5, seed=23)
    force = native.collision_force(SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0)), SEED,
                                   weights=per_particle_weights(len(masses)))
    copy = openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(force))
    assert native.as_native(copy).getSeed() == SEED
    results = []
    for f in (force, copy):
        context, integrator = make_context(make_system(masses, BOX, [f]), positions, velocities)
        integrator.step(3)
        results.append(state_arrays(context)[1])
    np.testing.assert_array_equal(results[0], results[1])
    assert not np.array_equal(results[0], velocities)


@pytest.mark.parametrize("platform", ["Reference", "CPU"])
def test_checkpoint_restart_continues_exactly(platform):
    positions, velocities, masses = fluid(BOX, n_per_cell=5, seed=29)
    force = native.collision_force(SRDCollision(0.7, 2, 130 * unit.degree, MBSThermostat(150.0)), SEED,
                                   geometry=GEOMETRY)
    context, integrator = make_context(make_system(masses, BOX, [force]), positions, velocities, platform=platform)
    assert_collision_restart_continues_exactly(context, integrator, force)


def test_works_with_langevin_middle():
    """Under LangevinMiddleIntegrator the collision acts as under Verlet. With zero friction and no
    forces the integrator leaves velocities alone (its noise is scaled by √(1 − e^0) = 0), so after
    each step the velocities must be NumPy's collision of the state the step started from, at steps 1
    and 2 (collisions 1 and 2), and unchanged at step 0. The integrator's v = Δx/Δt after the position
    update rounds by ~ε max|x|/Δt ≈ 1e-12 nm/ps (|x| ≤ 9.8 nm, Δt = 0.002 ps): allowed 8 ε max|x|/Δt."""
    positions, velocities, masses = fluid(BOX, n_per_cell=5, seed=31)
    srd = SRDCollision(0.7, 1, 130 * unit.degree)
    force = native.collision_force(srd, SEED, weights=np.zeros(len(masses)))
    system = make_system(masses, BOX, [force])
    integrator = openmm.LangevinMiddleIntegrator(150.0, 0.0, 0.002)
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("Reference"))
    context.setPositions(positions)
    context.setVelocities(velocities)
    for step_count in range(3):
        x_before, v_before = state_arrays(context)
        integrator.step(1)
        _, v_after = state_arrays(context)
        expected = (collide(x_before, v_before, masses, BOX, srd, SEED, step_count, weights=np.zeros(len(masses)))[0]
                    if step_count else v_before)
        rounding = 8 * np.finfo(float).eps * np.max(np.abs(x_before)) / 0.002
        assert np.max(np.abs(v_after - expected)) <= rounding
        if step_count:
            assert np.max(np.abs(expected - v_before)) > 0.1  # the collision did change them
    assert force.getLastCollisionStats(context)[0] == 2


def pass_rule(buffer_cells=True, atomistic_cells=False, passes=2, collision_interval=3):
    return SRDCollision(0.7, collision_interval, 120 * unit.degree,
                        MBSThermostat(150.0, buffer_cells, atomistic_cells, passes))


@pytest.mark.parametrize("flags", [(True, False), (False, True), (True, True)])
@pytest.mark.parametrize("mode", ["geometry", "weights"])
def test_thermostat_pass_matches_numpy_and_leaves_mpc_cells_alone(mode, flags):
    """A pass between collisions: the native kernel equals the NumPy definition; cells with P = 1 keep
    their velocities exactly; every cell's momentum is conserved; nothing rotates."""
    positions, velocities, masses = fluid(BOX, mixed_masses=True, seed=17)
    kw = source(mode, len(masses))
    if mode == "weights":  # blocks of whole LJ-region (w = 1) and MPC (w = 0) cells besides mixed ones
        kw["weights"][positions[:, 0] < 3.0] = 1.0
        kw["weights"][(positions[:, 0] >= 3.0) & (positions[:, 0] < 5.0)] = 0.0
    srd = pass_rule(*flags)
    step = 2**33 + 7  # a pass is keyed on the MD step
    expected, ref_stats = collide(positions, velocities, masses, BOX, srd, SEED, step, kT=KT, thermostat_pass=True, **kw)
    force = native.collision_force(srd, SEED, **kw)
    got, stats = native.collide(force, positions, velocities, masses, BOX, step, thermostat_pass=True)
    assert_collision_equal(got, expected, thermostat=True)  # a pass is a thermostat rescale
    assert stats["candidate_cells"] == ref_stats.candidate_cells > 20 and stats["collided_cells"] == 0
    # The pass's own grid: P per cell from it, as the kernel computes it.
    from openmm_mpc.physics.philox import DOMAIN_THERMOSTAT_PASS, GLOBAL_INDEX, uniforms
    shift = uniforms(SEED, GLOBAL_INDEX, step, 0, DOMAIN_THERMOSTAT_PASS)[:3] * 0.7
    flat, cells, shifted = assign_cells(positions, BOX, 0.7, shift)
    n_cells = int(np.prod(cells))
    mass = np.bincount(flat, masses, n_cells)
    with np.errstate(invalid="ignore"):
        if mode == "geometry":
            w_cell = GEOMETRY.placed(BOX).switching_weight(points_along_x(
                np.bincount(flat, masses * shifted[:, 0], n_cells) / mass - shift[0]), BOX)
        else:
            w_cell = np.bincount(flat, masses * kw["weights"], n_cells) / mass
    changed_cells = np.unique(flat[np.any(got != velocities, axis=1)])
    assert changed_cells.size == stats["candidate_cells"]
    if not flags[1]:
        assert np.all((w_cell[changed_cells] > 0) & (w_cell[changed_cells] < 1))
    if not flags[0]:
        assert np.all(w_cell[changed_cells] == 1)
    assert not np.any(np.isin(flat[w_cell[flat] == 0], changed_cells))  # MPC cells untouched
    for k in range(3):
        before, after = np.bincount(flat, masses * velocities[:, k], n_cells), np.bincount(flat, masses * got[:, k], n_cells)
        assert np.max(np.abs(after - before)) < 1e-12 * np.max(np.abs(before))
    # Rescaled, not rotated: each particle's relative velocity keeps its direction.
    vcm = np.stack([np.bincount(flat, masses * velocities[:, k], n_cells) for k in range(3)], 1) / mass[:, None]
    moved = np.any(got != velocities, axis=1)
    rel_before, rel_after = (velocities - vcm[flat])[moved], (got - vcm[flat])[moved]
    cosine = np.sum(rel_before * rel_after, 1) / np.linalg.norm(rel_before, axis=1) / np.linalg.norm(rel_after, axis=1)
    assert np.min(cosine) > 1 - 1e-12


def test_thermostat_pass_draws_the_canonical_cell_energy():
    """Cells at 300 K rescaled by one pass to 150 K: the mean relative kinetic energy per rescaled
    cell must be (3/2)(N_c − 1) k_B T at 150 K, within 4 standard errors of the Gamma spread."""
    positions, velocities, masses = fluid(BOX, seed=19, drift=(0, 0, 0))
    velocities = velocities * np.sqrt(2.0)  # 300 K
    srd = pass_rule(True, True)
    force = native.collision_force(srd, SEED, weights=np.full(len(masses), 0.5))
    got, stats = native.collide(force, positions, velocities, masses, BOX, 5, thermostat_pass=True)
    from openmm_mpc.physics.philox import DOMAIN_THERMOSTAT_PASS, GLOBAL_INDEX, uniforms
    flat, cells, _ = assign_cells(positions, BOX, 0.7, uniforms(SEED, GLOBAL_INDEX, 5, 0, DOMAIN_THERMOSTAT_PASS)[:3] * 0.7)
    n_cells = int(np.prod(cells))
    counts = np.bincount(flat, minlength=n_cells)
    mass = np.bincount(flat, masses, n_cells)
    used = counts >= 2
    assert stats["candidate_cells"] == used.sum()
    vcm = np.stack([np.bincount(flat, masses * got[:, k], n_cells) for k in range(3)], 1) / np.maximum(mass, 1e-300)[:, None]
    kinetic = 0.5 * np.bincount(flat, masses * np.sum((got - vcm[flat]) ** 2, 1), n_cells)[used]
    shape = 1.5 * (counts[used] - 1)
    expected, spread = np.sum(shape * KT), np.sqrt(np.sum(shape)) * KT
    assert abs(kinetic.sum() - expected) < 4 * spread
    assert kinetic.sum() < 0.6 * 0.5 * np.sum(masses * np.sum(velocities**2, 1))  # it did cool from 300 K


@pytest.mark.parametrize("platform", ["Reference", "CPU"])
def test_thermostat_passes_in_context_at_the_right_steps(platform):
    """Collision interval 7, two passes between collisions: passes at ⌊7/3⌋ = 2 and ⌊14/3⌋ = 4 steps
    after each collision (steps 2, 4, 9, 11, 16), collisions at 7 and 14, keyed as the NumPy side."""
    positions, velocities, masses = fluid(BOX, n_per_cell=5, seed=23)
    srd = pass_rule(True, False, 2, collision_interval=7)
    force = native.collision_force(srd, SEED, geometry=GEOMETRY)
    context, integrator = make_context(make_system(masses, BOX, [force]), positions, velocities, platform=platform,
                                       threads=2)
    pass_steps, collision_steps = [], []
    for step_count in range(0, 18):
        x_before, v_before = state_arrays(context)
        integrator.step(1)
        _, v_after = state_arrays(context)
        if step_count > 0 and step_count % 7 == 0:
            expected, _ = collide(x_before, v_before, masses, BOX, srd, SEED, step_count // 7, geometry=GEOMETRY, kT=KT)
            collision_steps.append(step_count)
        elif srd.is_thermostat_pass(step_count):
            expected, _ = collide(x_before, v_before, masses, BOX, srd, SEED, step_count, geometry=GEOMETRY, kT=KT,
                                  thermostat_pass=True)
            pass_steps.append(step_count)
            assert not np.allclose(expected, v_before)
            assert native.as_native(force).isThermostatPassStep(step_count)
        else:
            expected = v_before
        assert np.max(np.abs(v_after - expected)) <= in_context_tolerance(x_before, expected)
    assert pass_steps == [2, 4, 9, 11, 16] and collision_steps == [7, 14]
    xml = openmm.XmlSerializer.serialize(force)
    assert 'thermostatPasses="2"' in xml
    assert native.as_native(openmm.XmlSerializer.deserialize(xml)).getThermostatPasses() == 2


def test_thermostat_pass_steps_agree_with_python_for_many_intervals():
    from openmm_mpc.physics.collision import thermostat_pass_step
    for n in (2, 3, 7, 20, 30, 31):
        for m in range(0, n):
            thermostat = MBSThermostat(150.0, buffer_cells=True, passes_between_collisions=m)
            force = native.collision_force(SRDCollision(0.7, n, 2.0, thermostat), 1)
            steps = [s for s in range(0, 3 * n + 1) if force.isThermostatPassStep(s)]
            assert steps == [s for s in range(0, 3 * n + 1) if thermostat_pass_step(s, n, m)]
            assert len(steps) == 3 * m  # m per period, never on a collision step
            assert not any(s % n == 0 for s in steps)
