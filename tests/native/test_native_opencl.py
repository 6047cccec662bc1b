"""The MPC collision's device kernel (plugin/platforms/common) on OpenCL against the CPU collider.

Skipped, with the reason, where there is no OpenCL device or the OpenCL kernel library was not
built; failed instead where OPENMM_MPC_REQUIRE_OPENCL=1 (CI, which installs pocl).

Tolerances. Both sides start from the same float32-representable positions and velocities, so both
bin every particle alike. The device computes in double (also in single precision, where only the
stored velocities are rounded to float) but OpenMM compiles OpenCL programs with
-cl-fast-relaxed-math, so its cos, sin, log and pow are not the C library's. The integrators add
their own velocity rounding: the CPU platform's Verlet returns v = Δx/Δt (≈ ε max|x|/Δt ≈ 1e-12
nm/ps), OpenCL's v = (v Δt)/Δt (an ulp). Measured on pocl: ≤ 4.8e-13 of max|v| in double and mixed
(the CPU's Verlet rounding dominates), ≤ 5.7e-8 of max|v| in single (half a float ulp). Allowed:
double and mixed (velocities in double): 8 ε max|x|/Δt + 1e-11 max|v|; single: that plus 2 float ulps
of max|v| (2 · 2⁻²³ ≈ 2.4e-7).
"""

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import MBSThermostat, SlabGeometry, SRDCollision
from openmm_mpc.backends.reference.collision import assign_cells, grid_shift

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from native_helpers import (KT, assert_collision_restart_continues_exactly, fluid, make_system,  # noqa: E402
                            opencl_device, state_arrays)  # noqa: F401 - opencl_device: the fixture

pytestmark = pytest.mark.usefixtures("opencl_device")

BOX = np.array([9.8, 4.2, 4.2])  # 14 x 6 x 6 cells of 0.7 nm
SEED = 2**40 + 987654321
GEOMETRY = SlabGeometry(2.1, 1.4, center=4.0)
DT = 0.002
EPS = np.finfo(float).eps
FLOAT_ULP = 2.0**-23


def float32_state(seed, n_per_cell=5, mixed_masses=True):
    positions, velocities, masses = fluid(BOX, n_per_cell=n_per_cell, seed=seed, mixed_masses=mixed_masses)
    positions = np.mod(positions, BOX)  # OpenCL keeps positions as given; in the box both platforms agree on the cell
    return positions.astype(np.float32).astype(float), velocities.astype(np.float32).astype(float), masses


def context_on(platform, force, masses, positions, velocities, precision=None, step_count=0):
    system = make_system(masses, BOX, [force])
    properties = {"Precision": precision} if precision else ({"Threads": "2"} if platform == "CPU" else {})
    integrator = openmm.VerletIntegrator(DT)
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName(platform), properties)
    context.setPositions(positions)
    context.setVelocities(velocities)
    context.setStepCount(step_count)
    return context, integrator


def tolerance(precision, positions, velocities):
    cpu_verlet = 8 * EPS * np.max(np.abs(positions)) / DT
    device = 2 * FLOAT_ULP if precision == "single" else 1e-11
    return cpu_verlet + device * np.max(np.abs(velocities))


def rule(thermostat, interval=1, passes=0):
    return SRDCollision(0.7, interval, 130 * unit.degree,
                        MBSThermostat(150.0, True, True, passes) if thermostat else None)


def source(mode, n):
    if mode == "geometry":
        return {"geometry": GEOMETRY}
    weights = np.random.default_rng(3).uniform(0, 1, n)
    weights[: n // 4], weights[n // 4: n // 2] = 0.0, 1.0
    return {"weights": weights}


def collide_on(platform, srd, kw, state, precision=None, index=77):
    """One step whose start performs collision ``index``; (velocities after, stats, kernel name)."""
    positions, velocities, masses = state
    force = native.collision_force(srd, SEED, **kw)
    context, integrator = context_on(platform, force, masses, positions, velocities, precision,
                                     step_count=index * srd.collision_interval)
    integrator.step(1)
    return state_arrays(context)[1], force.getLastCollisionStats(context), force.getKernelName(context)


def test_opencl_runs_the_device_kernel():
    state = float32_state(1)
    _, _, name = collide_on("OpenCL", rule(False), {}, state, "double")
    assert name.startswith("common-compute collision kernel (double precision")
    _, _, cpu_name = collide_on("CPU", rule(False), {}, state)
    assert cpu_name.startswith("CPU collider")


@pytest.mark.parametrize("precision", ["double", "single", "mixed"])
@pytest.mark.parametrize("thermostat", [False, True])
@pytest.mark.parametrize("mode", ["geometry", "weights"])
def test_matches_cpu_collider(mode, thermostat, precision):
    """Same random stream (every count of the stats identical), velocities equal to rounding."""
    state = float32_state(5)
    kw = source(mode, len(state[2]))
    for index in (1, 77, 2**32 + 5):
        expected, cpu_stats, _ = collide_on("CPU", rule(thermostat), kw, state, index=index)
        got, stats, _ = collide_on("OpenCL", rule(thermostat), kw, state, precision, index=index)
        assert stats == cpu_stats and stats[3] > 100
        assert np.max(np.abs(got - expected)) <= tolerance(precision, state[0], expected)
        assert np.max(np.abs(got - state[1])) > 0.1  # it did collide


@pytest.mark.parametrize("precision", ["double", "single"])
@pytest.mark.parametrize("thermostat", [False, True])
def test_momentum_conserved_per_cell(precision, thermostat):
    """Per cell of the collision's grid: Σ m v before = after, to the rounding of the stored velocities
    (double: 1e-12 of the largest |p|; single: 2 float ulps of Σ m|v| in the cell, plus the Verlet's)."""
    positions, velocities, masses = float32_state(7)
    got, stats, _ = collide_on("OpenCL", rule(thermostat), {"weights": np.zeros(len(masses))},
                               (positions, velocities, masses), precision, index=3)
    assert stats[3] == stats[2] > 400  # w = 0: P = 1, every candidate collides
    flat, cells, _ = assign_cells(positions, BOX, 0.7, grid_shift(SEED, 3, 0.7))
    n_cells = int(np.prod(cells))
    for k in range(3):
        before = np.bincount(flat, masses * velocities[:, k], n_cells)
        after = np.bincount(flat, masses * got[:, k], n_cells)
        if precision == "double":
            allowed = 1e-12 * np.max(np.abs(before))
        else:
            allowed = 2 * FLOAT_ULP * np.bincount(flat, masses * (np.abs(velocities[:, k]) + np.abs(got[:, k])), n_cells)
        assert np.all(np.abs(after - before) <= allowed)


def test_weight_one_leaves_velocities_as_no_collision_would():
    """w = 1 everywhere: no cell collides, and the run equals the same run without the force, bit for bit."""
    positions, velocities, masses = float32_state(11)
    _, stats, _ = collide_on("OpenCL", rule(True), {"weights": np.ones(len(masses))}, (positions, velocities, masses),
                             "double", index=1)
    assert stats[1:] == [len(np.unique(assign_cells(positions, BOX, 0.7, grid_shift(SEED, 1, 0.7))[0])), 0, 0, 0]
    force = native.collision_force(rule(False), SEED, weights=np.ones(len(masses)))
    with_force, integrator = context_on("OpenCL", force, masses, positions, velocities, "double", step_count=1)
    integrator.step(1)
    system = make_system(masses, BOX)
    bare_integrator = openmm.VerletIntegrator(DT)
    bare = openmm.Context(system, bare_integrator, openmm.Platform.getPlatformByName("OpenCL"), {"Precision": "double"})
    bare.setPositions(positions)
    bare.setVelocities(velocities)
    bare_integrator.step(1)
    np.testing.assert_array_equal(state_arrays(with_force)[1], state_arrays(bare)[1])


@pytest.mark.parametrize("precision", ["double", "single"])
def test_independent_of_launch_configuration(monkeypatch, precision):
    """Work-group sizes 1, 32 and 128 (the kernel's default): bit for bit the same velocities."""
    state = float32_state(13)
    kw = source("geometry", len(state[2]))
    results = []
    for block in ("1", "32", "128"):
        monkeypatch.setenv("OPENMM_MPC_DEVICE_BLOCK_SIZE", block)
        results.append(collide_on("OpenCL", rule(True), kw, state, precision)[0])
    for other in results[1:]:
        np.testing.assert_array_equal(other, results[0])
    assert np.max(np.abs(results[0] - state[1])) > 0.1


def test_thermostat_passes_match_cpu_step_by_step():
    """Collision interval 7 with two thermostat passes: 18 steps on OpenCL and CPU, velocities
    equal to rounding after every step (the rounding of earlier steps carries over: allowed
    18 × the single-step double tolerance), and the last stats identical."""
    positions, velocities, masses = float32_state(17)
    srd = rule(True, interval=7, passes=2)
    runs = {}
    for platform, precision in (("CPU", None), ("OpenCL", "double")):
        force = native.collision_force(srd, SEED, geometry=GEOMETRY)
        context, integrator = context_on(platform, force, masses, positions, velocities, precision)
        trajectory = []
        for _ in range(18):
            integrator.step(1)
            trajectory.append(state_arrays(context)[1])
        runs[platform] = (np.array(trajectory), force.getLastCollisionStats(context))
    assert runs["CPU"][1] == runs["OpenCL"][1] and runs["CPU"][1][0] == 2
    allowed = 18 * tolerance("double", positions + 18 * DT * np.max(np.abs(velocities)), velocities)
    assert np.max(np.abs(runs["OpenCL"][0] - runs["CPU"][0])) <= allowed


def test_xml_round_trip_collides_identically():
    positions, velocities, masses = float32_state(23)
    force = native.collision_force(rule(True), SEED, weights=source("weights", len(masses))["weights"])
    copy = openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(force))
    results = []
    for f in (force, copy):
        context, integrator = context_on("OpenCL", f, masses, positions, velocities, "single")
        integrator.step(3)
        results.append(state_arrays(context)[1])
    np.testing.assert_array_equal(results[0], results[1])
    assert np.max(np.abs(results[0] - velocities)) > 0.1


@pytest.mark.parametrize("precision", ["double", "single"])
def test_checkpoint_restart_continues_exactly(precision):
    positions, velocities, masses = float32_state(29)
    force = native.collision_force(rule(True, interval=2), SEED, geometry=GEOMETRY)
    context, integrator = context_on("OpenCL", force, masses, positions, velocities, precision)
    assert_collision_restart_continues_exactly(context, integrator, force)


def test_weights_update_in_context():
    positions, velocities, masses = float32_state(31)
    force = native.collision_force(rule(False), SEED, weights=np.ones(len(masses)))
    context, integrator = context_on("OpenCL", force, masses, positions, velocities, "single")
    integrator.step(2)
    assert force.getLastCollisionStats(context)[3] == 0
    native.set_particle_weights(force, np.zeros(len(masses)), context)
    integrator.step(1)
    assert force.getLastCollisionStats(context)[3] > 400


@pytest.mark.parametrize("precision", ["double", "single"])
def test_non_finite_position_raises(precision):
    """A NaN position raises as on the CPU (the kernel flags it; the host reads the flag back)."""
    positions, velocities, masses = float32_state(37)
    positions[10, 1] = np.nan
    force = native.collision_force(rule(False), SEED)
    context, integrator = context_on("OpenCL", force, masses, positions, velocities, precision, step_count=1)
    with pytest.raises(Exception, match="a particle position is not finite"):
        integrator.step(1)


def test_matches_cpu_when_opencl_reorders_atoms():
    """A cutoff NonbondedForce (all parameters zero: no force) makes OpenCL sort its atoms spatially,
    so the device arrays are no longer in System order; the kernel maps them back (atom index array)
    and still equals the CPU collider to rounding, with identical stats."""
    positions, velocities, masses = float32_state(41, mixed_masses=False)  # identical particles: OpenCL may swap them
    kw = source("weights", len(masses))
    results = {}
    for platform, precision in (("CPU", None), ("OpenCL", "double")):
        nonbonded = openmm.NonbondedForce()
        nonbonded.setNonbondedMethod(openmm.NonbondedForce.CutoffPeriodic)
        nonbonded.setCutoffDistance(1.0)
        for _ in masses:
            nonbonded.addParticle(0.0, 0.3, 0.0)
        force = native.collision_force(rule(True, interval=7), SEED, **kw)
        system = make_system(masses, BOX, [nonbonded, force])
        integrator = openmm.VerletIntegrator(DT)
        properties = {"Precision": precision} if precision else {}
        context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName(platform), properties)
        context.setPositions(positions)
        context.setVelocities(velocities)
        context.setStepCount(7 * 11 - 1)  # one step without a collision (OpenCL sorts at its first forces), then collision 11
        integrator.step(2)
        results[platform] = (state_arrays(context)[1], force.getLastCollisionStats(context))
    assert results["OpenCL"][1] == results["CPU"][1]
    assert results["CPU"][1][0] == 11
    assert np.max(np.abs(results["OpenCL"][0] - results["CPU"][0])) <= 2 * tolerance("double", positions, velocities)


@pytest.mark.parametrize("precision", ["double", "single"])
def test_non_colliding_particles_are_left_alone_as_on_the_cpu(precision):
    """A solute's particles (MPCCollisionForce.setNonCollidingParticles) are in no cell on the device
    either: their velocities come back exactly as the integrator leaves them (an unforced step),
    and the rest collide as on the CPU (same stats, velocities to the tolerance above)."""
    state = float32_state(9)
    solute = list(range(0, len(state[2]), 7))  # every seventh particle, spread over every cell

    def collide(platform, precision=None):
        positions, velocities, masses = state
        force = native.collision_force(rule(True), SEED, geometry=GEOMETRY)
        force.setNonCollidingParticles(solute)
        context, integrator = context_on(platform, force, masses, positions, velocities, precision, step_count=77)
        integrator.step(1)
        return state_arrays(context)[1], force.getLastCollisionStats(context)

    expected, cpu_stats = collide("CPU")
    got, stats = collide("OpenCL", precision)
    assert stats == cpu_stats and stats[3] > 100
    # Untouched but for each integrator's own velocity rounding (the CPU's Verlet v = Δx/Δt, the
    # device's (v Δt)/Δt), the first term of the tolerance above; a collision changes them by ~0.1 nm/ps.
    untouched = tolerance(precision, state[0], state[1])
    assert np.max(np.abs(expected[solute] - state[1][solute])) <= 8 * EPS * np.max(np.abs(state[0])) / DT
    assert np.max(np.abs(got[solute] - state[1][solute])) <= untouched
    others = np.setdiff1d(np.arange(len(state[2])), solute)
    assert np.max(np.abs(got[others] - expected[others])) <= tolerance(precision, state[0], expected)
    assert np.max(np.abs(got[others] - state[1][others])) > 0.1  # the others did collide
