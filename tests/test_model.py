"""Each kind of scene builds only what it needs (reference backend)."""

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import ConstantIdentity, RandomWalkIdentity, build_model
from conftest import make_scene


def force_names(model):
    return sorted(model.system.getForce(i).getName() for i in range(model.system.getNumForces()))


@pytest.mark.parametrize("kind, scene, forces, driver_parts", [
    ("pure MPC", dict(atomistic_width=0.0, buffer_width=0.0), [], {"collide"}),
    ("pure LJ", dict(atomistic_width=4.9, buffer_width=0.0), ["LennardJones"], None),
    ("coupled", {}, ["BufferForce", "CMMotionRemover", "WeightedLennardJones"], {"collide", "weights"}),
    ("no buffer", dict(buffer_width=0.0), ["WeightedLennardJones"], {"collide", "weights"}),
    ("constant w = 0.5", dict(identity=ConstantIdentity(0.5)), ["WeightedLennardJones"], {"collide"}),
    ("constant w = 1", dict(identity=ConstantIdentity(1.0)), ["LennardJones"], None),
    ("constant w = 0", dict(identity=ConstantIdentity(0.0)), [], {"collide"}),
    ("random walk", dict(identity=RandomWalkIdentity(0.05)), ["WeightedLennardJones"], {"collide", "weights"}),
])
def test_scene_builds_what_it_needs(kind, scene, forces, driver_parts):
    model = build_model(make_scene(**scene))
    assert force_names(model) == forces, kind
    if driver_parts is None:
        assert model.driver is None
    else:
        parts = {name for name, present in (("collide", model.driver.collide_here),
                                            ("weights", model.driver.weight_interval)) if present}
        assert parts == driver_parts, kind
        if "weights" in parts:  # the identity's own interval: w(x) refresh or random-walk update
            assert model.driver.weight_interval == model.scene.identity.weight_update_interval(model.scene.run)


def test_pure_lj_nonbonded_has_the_same_forces_as_weighted_lj_with_w_one():
    from openmm_mpc.backends.reference.forces import weighted_lj_force
    scene = make_scene(atomistic_width=4.9, buffer_width=0.0, platform="Reference")
    plain = build_model(scene)
    weighted_system = openmm.XmlSerializer.clone(plain.system)
    weighted_system.removeForce(0)
    weighted_system.addForce(weighted_lj_force(scene.lennard_jones, np.ones(scene.n_particles)))
    forces = []
    for system in (plain.system, weighted_system):
        context = openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))
        context.setPositions(plain.positions)  # lattice start: no pair below the cap distance
        forces.append(context.getState(getForces=True).getForces(asNumpy=True).value_in_unit(
            unit.kilojoule_per_mole / unit.nanometer))
    assert np.abs(forces[0]).max() > 1.0
    assert np.abs(forces[0] - forces[1]).max() <= 1e-10 * np.abs(forces[0]).max()


def test_momentum_remover_stops_the_buffer_force_from_making_a_flow():
    """A table pushing +x in both buffers gives the fluid a net force F_net; with the CMMotionRemover
    that comes with the buffer force, the momentum left after a step is that step's impulse
    F_net dt only, instead of growing by it at every step."""
    scene = make_scene(platform="Reference")
    model = build_model(scene)
    simulation = model.create_simulation()
    x = np.linspace(0, scene.box.lengths[0], 50)
    model.buffer_force.set_table(x, np.full(50, 20.0), simulation.context)
    simulation.step(90)
    state = simulation.context.getState(getVelocities=True, getPositions=True)
    velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    momentum = np.sum(model.masses[:, None] * velocities, axis=0)
    in_buffer = scene.geometry.in_buffer(positions, scene.box.lengths).sum()
    one_step = 20.0 * in_buffer * scene.run.time_step  # ± the few particles that crossed an edge in the last step
    assert momentum[0] == pytest.approx(one_step, rel=0.05)
    assert np.abs(momentum[1:]).max() < 1e-9 * one_step
