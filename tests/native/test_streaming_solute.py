"""MPCStreamingIntegrator with a solute: the solute's own forces (restricted to it by the merge) are
evaluated for the solute alone, through the Context or in a private Context of the solute's own System
(``solute_system``), the solute is integrated at every step, and the rest of the fluid still streams
(``foreign_forces_on_solute``)."""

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


def with_solute_system(model, **settings):
    """The streaming integrator with the model's solute System (its own forces over its particles alone)."""
    return native.streaming_integrator(model.scene.run.time_step, foreign_forces_on_solute=True,
                                       solute_system=(model.solute_system, model.solute_indices), **settings)


@pytest.mark.parametrize("platform", ["Reference", "CPU"])
def test_the_solute_system_in_its_own_context_equals_every_step_integration(platform):
    """The solute's own forces from its private Reference Context, not through the Context: the same run
    and bound as test_streaming_with_a_solute_equals_every_step_integration_to_rounding, against
    VerletIntegrator on Reference for both platforms. The private Context computes the solute's forces
    in double precision, where the CPU platform's own copy of the WCA would run in single (whose rounding
    moves a bead by ~1e-7 nm in 80 steps, as the CPU Verlet run does); the plugin's CPU forces are double.
    A force left out or doubled would move a bead by >= 1e-4 nm."""
    model = build_model(solvated())
    streaming = with_solute_system(model)
    context, (x_stream, v_stream) = run(model, streaming, 37, 10, platform)
    _, (x_verlet, v_verlet) = run(model, openmm.VerletIntegrator(model.scene.run.time_step), 37, 10, "Reference")
    assert streaming.usesStreaming() and streaming.usesSoluteContext()
    assert np.abs(x_stream - x_verlet).max() < 1e-9
    assert np.abs(v_stream - v_verlet).max() < 1e-8


def test_a_solute_system_whose_forces_differ_is_not_used():
    """A solute System with FENE bonds 10% stiffer than the Context's: the check at the first step finds
    forces that differ by far more than 1e-4 of the largest (about 10% of the bond forces), so the
    integrator evaluates the solute's forces through the Context, and the run is VerletIntegrator's to
    the bound above."""
    model = build_model(solvated())
    stiffer = openmm.XmlSerializer.clone(model.solute_system)
    fene = next(force for force in stiffer.getForces() if isinstance(force, openmm.CustomBondForce))
    fene.setGlobalParameterDefaultValue(0, 1.1 * fene.getGlobalParameterDefaultValue(0))
    streaming = native.streaming_integrator(model.scene.run.time_step, foreign_forces_on_solute=True,
                                            solute_system=(stiffer, model.solute_indices))
    context, (x_stream, _) = run(model, streaming, 37, 4)
    _, (x_verlet, _) = run(model, openmm.VerletIntegrator(model.scene.run.time_step), 37, 4)
    assert streaming.usesStreaming() and not streaming.usesSoluteContext()
    assert np.abs(x_stream - x_verlet).max() < 1e-9


def test_the_model_gives_its_integrator_the_solute_system_and_xml_keeps_it():
    model = build_model(solvated())
    integrator = model.integrator()
    assert integrator.hasSoluteSystem()
    assert list(integrator.getSoluteSystemParticles()) == list(model.solute_indices)
    copy = native.as_native(openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(integrator)))
    assert copy.hasSoluteSystem() and list(copy.getSoluteSystemParticles()) == list(model.solute_indices)
    assert (openmm.XmlSerializer.serialize(copy.getSoluteSystem())
            == openmm.XmlSerializer.serialize(model.solute_system))
    simulation = model.create_simulation("CPU")
    simulation.step(40)
    assert simulation.integrator.usesStreaming() and simulation.integrator.usesSoluteContext()


@pytest.mark.parametrize("particles, message", [([0, 1], "one distinct particle index"),
                                                 ([0, 0, 1, 2, 3, 4], "one distinct particle index"),
                                                 ([-1, 1, 2, 3, 4, 5], "one distinct particle index")])
def test_a_solute_system_with_wrong_particles_is_refused(particles, message):
    model = build_model(solvated())
    with pytest.raises(ValueError, match=f"solute_system: needs {message}"):
        native.streaming_integrator(0.002, foreign_forces_on_solute=True, solute_system=(model.solute_system, particles))
    with pytest.raises(TypeError, match="solute_system"):
        native.streaming_integrator(0.002, solute_system=model.solute_system)


def test_a_solute_with_reciprocal_space_keeps_its_forces_in_the_context():
    """PME's grid is the whole box's: such a solute gets no private Context (it would run PME on the
    Reference platform), and the integrator evaluates its forces through the Context."""
    system, topology, positions = polymer(nonbonded="pme")
    scene = solvated().replace(solute=Solute(system, topology, positions))
    model = build_model(scene)
    assert model.solute_system is None
    assert not model.integrator().hasSoluteSystem()


def test_a_restart_with_the_solute_context_in_a_new_context_is_bit_exact():
    """A checkpoint at step 45 (between collisions) loaded into a new Context with a new integrator, whose
    private solute Context is built (and checked against the Context) at its first step: the next 50
    steps equal the uninterrupted run's bit for bit on Reference (the private Context holds no state, and
    the check's force evaluation changes nothing the streaming uses)."""
    model = build_model(solvated())
    first_integrator = with_solute_system(model, momentum_removal=True)
    context, _ = run(model, first_integrator, 45)
    checkpoint = context.createCheckpoint()
    first_integrator.step(50)
    uninterrupted = state_arrays(context)
    second_integrator = with_solute_system(model, momentum_removal=True)
    restarted = openmm.Context(openmm.XmlSerializer.clone(model.system), second_integrator,
                               openmm.Platform.getPlatformByName("Reference"))
    restarted.loadCheckpoint(checkpoint)
    second_integrator.step(50)
    assert first_integrator.usesSoluteContext() and second_integrator.usesSoluteContext()
    again = state_arrays(restarted)
    np.testing.assert_array_equal(uninterrupted[0], again[0])
    np.testing.assert_array_equal(uninterrupted[1], again[1])
