"""MPCStreamingIntegrator with a solute: the solute's own forces (restricted to it by the merge) are
evaluated through the Context for the solute alone, the solute is integrated at every step, and the
rest of the fluid still streams (``foreign_forces_on_solute``)."""

import numpy as np
import openmm
import pytest

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from openmm_mpc import MBSThermostat, Solute, build_model  # noqa: E402
from native_helpers import state_arrays  # noqa: E402
from solute_helpers import EPSILON, SIGMA, polymer, sphere_scene  # noqa: E402


def solvated(**settings):
    """A 6-bead polymer (harmonic bonds, WCA beads) in the middle of a 4.2 nm box, atomistic sphere of 1 nm
    with a 0.7 nm shell, the default thermostat's buffer-cell passes, native backend."""
    system, topology, positions = polymer()
    scene = sphere_scene(backend="native", **settings)
    thermostat = MBSThermostat(150.0, buffer_cells=True, passes_between_collisions=2)
    return scene.replace(solute=Solute(system, topology, positions, sigma=SIGMA, epsilon=EPSILON),
                         collision=scene.collision.replace(thermostat=thermostat))


def run(model, integrator, steps, calls=1, platform="Reference", system=None):
    context = openmm.Context(system or openmm.XmlSerializer.clone(model.system), integrator,
                             openmm.Platform.getPlatformByName(platform))
    context.setPositions(model.positions)
    context.setVelocities(model.velocities)
    for _ in range(calls):
        integrator.step(steps)
    return context, state_arrays(context)


@pytest.mark.parametrize("platform", ["Reference", "CPU"])
def test_streaming_with_a_solute_equals_every_step_integration_to_rounding(platform):
    """370 steps (12 collisions): the streaming run equals VerletIntegrator's to rounding, with the same
    bound and reasoning as the solvent-only test in test_streaming_integrator.py (|Δx| < 1e-9 nm,
    |Δv| < 1e-8 nm/ps; a bond, bead or solute-solvent force missed or applied to a streamed particle
    would differ by ≥ 1e-4), while most of the solvent is not integrated at every step."""
    model = build_model(solvated())
    n, n_solute = len(model.masses), len(model.solute_indices)
    streaming = native.streaming_integrator(model.scene.run.time_step, foreign_forces_on_solute=True)
    context, (x_stream, v_stream) = run(model, streaming, 37, 10, platform)  # diagnostics need the live Context
    _, (x_verlet, v_verlet) = run(model, openmm.VerletIntegrator(model.scene.run.time_step), 37, 10, platform)
    # the passes run on the active particles (forced and drifting), the solute left out of them
    assert streaming.usesStreaming() and n_solute <= streaming.getNumForcedParticles() < streaming.getNumActiveParticles() < n
    assert np.abs(x_stream - x_verlet).max() < 1e-9
    assert np.abs(v_stream - v_verlet).max() < 1e-8


def test_the_solute_is_integrated_wherever_it_is():
    """The region moved away from the polymer (its sphere 2.1 nm off, minimum image): no solvent particle
    near the polymer feels a force, but the polymer's bonds and beads still act and it must move as under
    Verlet (300 steps: the bound of the test above; the lone chain's chaos took 600 steps past it);
    debug mode counts no violation."""
    scene = solvated()
    model = build_model(scene.replace(geometry=scene.geometry.replace(center=(0.3, 0.3, 0.3))))
    streaming = native.streaming_integrator(model.scene.run.time_step, foreign_forces_on_solute=True,
                                            debug_checks=True)
    context, (x_stream, _) = run(model, streaming, 30, 10, "CPU")
    _, (x_verlet, _) = run(model, openmm.VerletIntegrator(model.scene.run.time_step), 30, 10, "CPU")
    solute = model.solute_indices
    assert streaming.usesStreaming() and streaming.getNumViolations() == 0
    assert np.abs(x_stream[solute] - x_verlet[solute]).max() < 1e-9
    assert np.abs(x_stream[solute] - model.positions._value[solute]).max() > 0.05  # it did move


def test_without_the_flag_or_with_a_cmmotionremover_every_particle_is_integrated():
    """Without ``foreign_forces_on_solute`` the solute's forces may act anywhere; a CMMotionRemover moves
    every particle whatever the flag says: either way every particle is integrated, which is
    VerletIntegrator to the last bit on Reference."""
    model = build_model(solvated())
    with_remover = openmm.XmlSerializer.clone(model.system)
    with_remover.addForce(openmm.CMMotionRemover(1))
    dt = model.scene.run.time_step
    for flag, system in ((False, None), (True, with_remover)):
        streaming = native.streaming_integrator(dt, foreign_forces_on_solute=flag)
        context, (x_stream, _) = run(model, streaming, 40, system=system and openmm.XmlSerializer.clone(system))
        _, (x_verlet, _) = run(model, openmm.VerletIntegrator(dt), 40, system=system and openmm.XmlSerializer.clone(system))
        assert not streaming.usesStreaming()
        np.testing.assert_array_equal(x_stream, x_verlet)


def test_the_model_streams_with_a_solute_and_the_flag_survives_xml():
    model = build_model(solvated())
    integrator = model.integrator()
    assert integrator.getForeignForcesOnSolute()
    copy = native.as_native(openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(integrator)))
    assert copy.getForeignForcesOnSolute()
    simulation = model.create_simulation("CPU")
    simulation.step(60)
    assert simulation.integrator.usesStreaming()
    assert simulation.integrator.getNumForcedParticles() < len(model.masses) / 2
