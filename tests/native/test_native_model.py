"""The native backend behind the scene and model: the same physics as the reference backend."""

import numpy as np
import openmm
import pytest
from openmm import unit

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from openmm_mpc import ConstantIdentity, RandomWalkIdentity, build_model  # noqa: E402
from openmm_mpc.cli import main  # noqa: E402
from conftest import make_scene  # noqa: E402
from lj_reference import weighted_lj_pair_sum  # noqa: E402

FORCE = unit.kilojoule_per_mole / unit.nanometer


def lj_forces(model, positions, platform="Reference"):
    model.lj_force.setForceGroup(3)
    context = openmm.Context(model.system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName(platform))
    context.setPositions(positions * unit.nanometer)
    state = context.getState(getForces=True, getEnergy=True, groups={3})
    return state.getForces(asNumpy=True).value_in_unit(FORCE), state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)


def test_auto_backend_is_native_where_built():
    assert build_model(make_scene().replace(backend="auto")).backend == "native"


def test_native_lj_with_capped_core_matches_the_pair_sum():
    """Random (overlapping) positions: pairs below the 0.8 σ cap take the capped branch in both."""
    scene = make_scene().replace(backend="native")
    model = build_model(scene)
    rng = np.random.default_rng(3)
    positions = rng.uniform(size=(scene.n_particles, 3)) * scene.box.lengths
    weights = scene.geometry.switching_weight(positions, scene.box.lengths)
    box = np.array(scene.box.lengths)
    expected, energy, scale = weighted_lj_pair_sum(positions, weights, box, scene.lennard_jones)
    delta = positions[:, None] - positions[None]
    delta -= box * np.round(delta / box)
    distance = np.linalg.norm(delta, axis=2)
    active = np.outer(weights, weights) > 0
    np.fill_diagonal(distance, np.inf)
    assert np.sum((distance < scene.lennard_jones.cap_distance) & active) > 10  # the cap is exercised
    forces, got_energy = lj_forces(model, positions)
    assert np.abs(forces - expected).max() <= 1e-9 * np.abs(expected).max()
    assert got_energy == pytest.approx(energy, rel=1e-9)


@pytest.mark.parametrize("identity", [None, ConstantIdentity(0.4), RandomWalkIdentity(0.05, update_interval=3)])
def test_native_and_reference_runs_agree(identity):
    """Same scene, same seed, Reference platform: after 65 steps (two collisions, identity updates)
    the two backends' states agree to rounding (the thermostatted collision to a few ulps; LJ sums differ in order)."""
    states = []
    for backend in ("reference", "native"):
        model = build_model(make_scene(identity=identity, platform="Reference").replace(backend=backend))
        simulation = model.create_simulation()
        simulation.step(65)
        state = simulation.context.getState(getPositions=True, getVelocities=True)
        states.append((state.getPositions(asNumpy=True)._value, state.getVelocities(asNumpy=True)._value))
    assert np.abs(states[0][0] - states[1][0]).max() < 1e-8
    assert np.abs(states[0][1] - states[1][1]).max() < 1e-7


def test_native_default_scene_runs_without_a_driver():
    """No Python between steps, and yet the collision is the package's: at step 31 the MPCCollision
    force performs collision 1 on the state after step 30, with the cell statistics that the NumPy
    definition gives for that state, the scene's geometry (P = 1 − w(x_cm)) and seed."""
    from openmm_mpc.backends.reference.collision import collide

    scene = make_scene(platform="Reference").replace(backend="native")
    model = build_model(scene)
    assert model.driver is None  # w(x) and collisions are both computed inside the forces
    names = sorted(model.system.getForce(i).getName() for i in range(model.system.getNumForces()))
    # No CMMotionRemover: the streaming integrator (the default) zeroes the momentum at collisions.
    assert names == ["BufferForce", "MPCCollision", "WeightedLennardJones"] and model.streaming
    simulation = model.create_simulation()
    simulation.step(30)
    state = simulation.context.getState(getPositions=True, getVelocities=True)
    x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    v = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    simulation.step(1)
    _, expected = collide(x, v, model.masses, scene.box.lengths, scene.collision, scene.run.seed, 1,
                          geometry=scene.geometry, kT=scene.kT)
    assert expected.collided_cells > 20 and expected.candidate_cells < expected.occupied_cells  # LJ cells skip
    assert list(model.collision_force.getLastCollisionStats(simulation.context)) == [
        1, expected.occupied_cells, expected.candidate_cells, expected.collided_cells, expected.collided_particles]


@pytest.mark.parametrize("passes", [0, 2])
def test_native_restart_is_bit_identical(tmp_path, passes):
    """Resumed at step 30 (a collision): with thermostat passes, those at 40 and 50 follow the resume."""
    scene = make_scene(platform="Reference", steps=60, report_interval=10).replace(backend="native")
    scene = scene.replace(collision=scene.collision.replace(
        thermostat=scene.collision.thermostat.replace(buffer_cells=True, passes_between_collisions=passes)))
    config = tmp_path / "scene.toml"
    scene.to_toml(config)
    assert main(["run", "--config", str(config), "--out", str(tmp_path / "a")]) == 0
    assert main(["run", "--config", str(config), "--out", str(tmp_path / "b"), "--steps", "30",
                 "--checkpoint-every", "30"]) == 0
    assert main(["run", "--resume", str(tmp_path / "b"), "--steps", "60"]) == 0
    read = lambda d: openmm.XmlSerializer.deserialize((tmp_path / d / "final_state.xml").read_text())
    a, b = read("a"), read("b")
    assert np.array_equal(a.getPositions(asNumpy=True)._value, b.getPositions(asNumpy=True)._value)
    assert np.array_equal(a.getVelocities(asNumpy=True)._value, b.getVelocities(asNumpy=True)._value)


@pytest.mark.parametrize("atomistic_cells", [False, True])
@pytest.mark.parametrize("per_position", [True, False])
def test_native_buffer_cell_thermostat_equals_numpy(per_position, atomistic_cells):
    from openmm_mpc import MBSThermostat, SlabGeometry, SRDCollision
    from openmm_mpc.backends.reference.collision import collide
    box = np.array([9.8, 4.2, 4.2])
    rng = np.random.default_rng(8)
    n = int(8 * np.prod(box / 0.7))
    positions = rng.uniform(size=(n, 3)) * box
    velocities = rng.normal(size=(n, 3)) * 0.2
    masses = np.full(n, 39.948)
    geometry = SlabGeometry(2.1, 2.8).placed(box)
    weights = None if per_position else rng.uniform(size=n)
    if not per_position:
        weights[: n // 3] = 1.0  # LJ-region particles: cells of w = 1 exist for the atomistic-cell thermostat
    rule = SRDCollision(0.7, 1, 130 * unit.degree, MBSThermostat(150.0, buffer_cells=True,
                                                                 atomistic_cells=atomistic_cells))
    expected, expected_stats = collide(positions, velocities, masses, box, rule, 5, 9,
                                       geometry=geometry if per_position else None, weights=weights,
                                       kT=0.00831446261815324 * 150.0)
    force = native.collision_force(rule, 5, geometry=geometry if per_position else None, weights=weights)
    got, stats = native.collide(force, positions, velocities, masses, box, 9)
    # Thermostatted cells: a few ulps (see ULPS in test_native_collision.py; measured ≤ 0.5 ε max|v|).
    assert np.abs(got - expected).max() <= 8 * np.finfo(float).eps * np.abs(expected).max()
    assert stats["candidate_cells"] == expected_stats.candidate_cells
    assert stats["collided_cells"] == expected_stats.collided_cells
    xml = openmm.XmlSerializer.serialize(force)
    restored = native.as_native(openmm.XmlSerializer.deserialize(xml))
    assert restored.getOption("thermostat.buffer_cells")
    assert restored.getOption("thermostat.atomistic_cells") == atomistic_cells


def test_neighbor_list_skin_reaches_the_force_and_does_not_change_it():
    """The skin is a speed knob: a list built with 0.15 nm of skin and reused over 150 steps must
    give the forces of a list rebuilt at every call (Reference platform, skin 0), to rounding."""
    scene = make_scene().replace(backend="native", neighbor_list_skin=0.15 * unit.nanometer)
    model = build_model(scene)
    assert model.lj_force.getSkin() == pytest.approx(0.15)
    simulation = model.create_simulation()
    model.lj_force.setForceGroup(3)
    simulation.context.reinitialize(preserveState=True)
    simulation.step(150)
    state = simulation.context.getState(getPositions=True, getForces=True, groups={3})
    positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    reused = state.getForces(asNumpy=True).value_in_unit(FORCE)
    rebuilt, _ = lj_forces(build_model(scene.replace(neighbor_list_skin=0.0)), positions)
    # Same pairs, possibly summed in another order: each force is a sum of ~50 pair terms, so rounding
    # is ≲ 50 ε Σ|f_ij|, ~1e-14 of max|F| (measured 1.7e-16). A pair the reused list missed adds at least
    # w_i w_j |F(r_c)| = w_i w_j · 0.114 kJ/mol/nm, 3e-4 of max|F| ≈ 340 for w = 1: allowed 1e-12.
    assert np.max(np.abs(reused - rebuilt)) <= 1e-12 * np.max(np.abs(rebuilt))
    with pytest.raises(ValueError, match="neighbor_list_skin"):
        scene.replace(neighbor_list_skin=-0.1)


def test_native_and_reference_runs_agree_with_thermostat_passes():
    """Four thermostat passes between the collisions (every 30 steps: passes at 6, 12, 18, 24 after
    each): after 65 steps (two collisions, nine passes) the two backends agree to rounding."""
    from openmm_mpc import MBSThermostat, SRDCollision
    states = []
    for backend in ("reference", "native"):
        scene = make_scene(platform="Reference").replace(backend=backend)
        scene = scene.replace(collision=SRDCollision(0.7, 30, 126.5 * unit.degree,
                                                     MBSThermostat(150.0, buffer_cells=True,
                                                                                   passes_between_collisions=4)))
        simulation = build_model(scene).create_simulation()
        simulation.step(65)
        state = simulation.context.getState(getPositions=True, getVelocities=True)
        states.append((state.getPositions(asNumpy=True)._value, state.getVelocities(asNumpy=True)._value))
    assert np.abs(states[0][0] - states[1][0]).max() < 1e-8
    assert np.abs(states[0][1] - states[1][1]).max() < 1e-7
    # The passes act: without them the run differs by far more than rounding.
    scene = make_scene(platform="Reference").replace(backend="native")
    scene = scene.replace(collision=SRDCollision(0.7, 30, 126.5 * unit.degree, MBSThermostat(150.0, buffer_cells=True)))
    simulation = build_model(scene).create_simulation()
    simulation.step(65)
    velocities = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True)._value
    assert np.abs(velocities - states[1][1]).max() > 1e-3
