"""A solute on the native backend: WeightedLJForce.setSoluteParticles against a brute-force pair sum and
the reference backend, its XML round trip, and a short run."""

import numpy as np
import openmm
import pytest
from openmm import unit

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from lj_reference import solute_solvent_pair_sum, weighted_lj_pair_sum  # noqa: E402
from solute_helpers import EPSILON, SIGMA, polymer, sphere_scene  # noqa: E402

from openmm_mpc import solvate  # noqa: E402
from openmm_mpc.run.guard import StabilityGuard  # noqa: E402

KJ, NM = unit.kilojoule_per_mole, unit.nanometer
SOLUTE_SIGMA = np.array([0.30, 0.34, 0.38, 0.34, 0.42, 0.34])
SOLUTE_EPSILON = np.array([0.5, 0.99774, 1.5, 0.99774, 0.7, 2.0])


def solvated(backend, **options):
    system, topology, positions = polymer()
    return solvate(system, topology, positions, scene=sphere_scene(backend), sigma=SOLUTE_SIGMA,
                   epsilon=SOLUTE_EPSILON, follow_interval=0, **options)


def lj_energy_forces(model, positions, platform="Reference"):
    """Energy and forces of the model's LJ forces alone (group 7) at ``positions``."""
    for force in (model.lj_force, model.solute_lj_force):
        if force is not None:
            force.setForceGroup(7)
    simulation = model.create_simulation(platform=platform)
    simulation.context.setPositions(positions)
    if model.driver is not None:
        model.driver.use_scene(model.scene, simulation.context)  # per-particle w of these positions
    state = simulation.context.getState(getEnergy=True, getForces=True, groups={7})
    return state.getPotentialEnergy().value_in_unit(KJ), state.getForces(asNumpy=True).value_in_unit(KJ / NM)


def close_positions(model):
    positions = model.positions.value_in_unit(NM).copy()
    positions[-1] = positions[0] + [0.25, 0.0, 0.0]  # inside bead 0's capped core (0.8 σ_ij = 0.256 nm)
    return positions


@pytest.mark.parametrize("platform", ["Reference", "CPU"])
def test_the_native_lj_force_with_a_solute_is_the_brute_force_sum(platform):
    model = solvated("native")
    positions = close_positions(model)
    energy, forces = lj_energy_forces(model, positions, platform)
    scene = model.scene
    box = np.array(scene.box.lengths)
    weights = model.current_weights(positions)
    solvent_weights = weights.copy()
    solvent_weights[model.solute_indices] = 0.0
    f_solvent, e_solvent, s_solvent = weighted_lj_pair_sum(positions, solvent_weights, box, scene.lennard_jones)
    f_solute, e_solute, s_solute = solute_solvent_pair_sum(positions, weights, model.solute_indices, SOLUTE_SIGMA,
                                                           SOLUTE_EPSILON, box, scene.lennard_jones)
    scale = s_solvent + s_solute
    assert e_solute != 0.0 and np.all(weights[model.solute_indices] == 1.0)
    # Two sums of the same pair terms in another order: rounding of about 1e-16 of Σ|f r| per particle.
    assert abs(energy - (e_solvent + e_solute)) <= 1e-9 * np.sum(scale) / 2
    assert np.all(np.abs(forces - (f_solvent + f_solute)) <= 1e-9 * (scale[:, None] + 1e-12))


def test_native_and_reference_models_give_the_same_lj_energy_and_forces():
    reference, native_model = solvated("reference"), solvated("native")
    positions = close_positions(reference)
    e_ref, f_ref = lj_energy_forces(reference, positions)
    e_nat, f_nat = lj_energy_forces(native_model, positions)
    assert abs(e_ref - e_nat) <= 1e-9 * abs(e_ref)
    assert np.max(np.abs(f_ref - f_nat)) <= 1e-9 * np.max(np.abs(f_ref))


def test_the_solute_particles_survive_an_xml_round_trip():
    model = solvated("native")
    force = native.as_native(openmm.XmlSerializer.clone(model.lj_force))
    assert force.getSoluteIndices() == list(range(6))
    assert np.array_equal(force.getSoluteSigmas(), SOLUTE_SIGMA)
    assert np.array_equal(force.getSoluteEpsilons(), SOLUTE_EPSILON)
    collision = native.as_native(openmm.XmlSerializer.clone(model.collision_force))
    assert collision.getNonCollidingParticles() == list(range(6))  # the solute never collides


def test_a_solute_index_outside_the_system_is_refused():
    force = native.weighted_lj_force(sphere_scene("native").lennard_jones, 0.05, weights=np.ones(4))
    force.setSoluteParticles([0, 9], [SIGMA, SIGMA], [EPSILON, EPSILON])
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(*(openmm.Vec3(*row) for row in 4.2 * np.eye(3)))
    for _ in range(4):
        system.addParticle(39.948)
    system.addForce(force)
    with pytest.raises(Exception, match="solute index is not a particle"):
        openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))
    with pytest.raises(Exception, match="one sigma and one epsilon per index"):
        force.setSoluteParticles([0], [SIGMA, SIGMA], [EPSILON])


def test_a_following_run_keeps_the_solute_in_the_core_and_the_guard_quiet():
    system, topology, positions = polymer()
    model = solvate(system, topology, positions, scene=sphere_scene("native"), sigma=SIGMA, epsilon=EPSILON)
    simulation = model.create_simulation(platform="CPU")
    guard = StabilityGuard(model, interval=50)
    simulation.reporters.append(guard)
    reach = []
    for _ in range(10):
        simulation.step(100)
        x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(NM)[:6]
        reach.append(model.scene.geometry.distance(x, model.scene.box.lengths).max())
    assert guard.last_good_step == 1000
    assert max(reach) < model.scene.geometry.inner_distance
    # The region followed the solute: its centre is the solute's centre of mass to the last step's drift.
    com = model.masses[:6] @ x / model.masses[:6].sum()
    assert np.linalg.norm(np.asarray(model.scene.geometry.center) - np.mod(com, 4.2)) < 0.01
