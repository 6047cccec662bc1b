"""MPCStreamingIntegrator (issue 16): leapfrog for the particles that can feel a force before the next
collision, straight-line streaming once per collision for the others."""

import numpy as np
import openmm
import pytest
from openmm import unit

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from openmm_mpc import MBSThermostat, SphereGeometry, build_model  # noqa: E402
from conftest import make_scene  # noqa: E402
from native_helpers import state_arrays  # noqa: E402

PLATFORMS = ["Reference", "CPU"]


def scene_with_passes(**settings):
    """A 14 × 3 × 3-cell slab scene (880 particles, w > 0 over 2.5 of 9.8 nm) with the default thermostat's
    buffer-cell passes (two per collision), native backend."""
    scene = make_scene(box=(9.8, 2.1, 2.1), backend="native", **settings)
    thermostat = MBSThermostat(150.0, buffer_cells=True, passes_between_collisions=2)
    return scene.replace(collision=scene.collision.replace(thermostat=thermostat))


def context_of(model, integrator, platform="Reference"):
    context = openmm.Context(openmm.XmlSerializer.clone(model.system), integrator,
                             openmm.Platform.getPlatformByName(platform))
    context.setPositions(model.positions)
    context.setVelocities(model.velocities)
    return context


def run(model, integrator, calls, steps, platform="Reference"):
    context = context_of(model, integrator, platform)
    for _ in range(calls):
        integrator.step(steps)
    return context, state_arrays(context)


def momentum(context, masses):
    return masses @ state_arrays(context)[1]


@pytest.mark.parametrize("platform", PLATFORMS)
def test_every_particle_active_is_verlet(platform):
    """With a reach margin longer than the box every particle is integrated every step: the arithmetic is
    VerletIntegrator's, operation for operation, and the forces are summed in the Context's order, so on
    Reference (LJ list rebuilt at every evaluation) the trajectory (LJ, buffer force, collisions and
    passes) is identical to the last bit. On CPU the LJ Verlet list is rebuilt at every selection (the
    subset's indices change) instead of when a particle has moved skin/2, and the pair loop follows the
    list's order: the forces differ in summation order (1e-16 relative), which 185 steps of LJ chaos
    leave below 1e-11 nm."""
    model = build_model(scene_with_passes())
    streaming = native.streaming_integrator(model.scene.run.time_step, reach_margin=100.0)
    context, (x_stream, v_stream) = run(model, streaming, 5, 37, platform)  # diagnostics need the live Context
    _, (x_verlet, v_verlet) = run(model, openmm.VerletIntegrator(model.scene.run.time_step), 5, 37, platform)
    assert streaming.usesStreaming() and streaming.getNumActiveParticles() == model.scene.n_particles
    if platform == "Reference":
        np.testing.assert_array_equal(x_stream, x_verlet)
        np.testing.assert_array_equal(v_stream, v_verlet)
    else:
        assert np.abs(x_stream - x_verlet).max() < 1e-11 and np.abs(v_stream - v_verlet).max() < 1e-10


@pytest.mark.parametrize("platform", PLATFORMS)
def test_streamed_trajectories_equal_every_step_integration_to_rounding(platform):
    """Over 370 steps (12 collisions, 24 thermostat passes run on the active particles only) the streaming
    run equals VerletIntegrator's. The two differ by rounding only: a streamed particle moves by (k dt) v
    once instead of k additions (each step's velocity recomputed from the displacement), ~1e-16 relative a
    step; the LJ region's chaos (Lyapunov time ~ 1 ps) amplifies that by at most ~e^4 over 3.7 ps. So
    |Δx| < 1e-9 nm and |Δv| < 1e-8 nm/ps bound rounding with a factor 100 to spare, while any particle
    that felt a wrong force, missed a pass or was streamed through the buffer would differ by ≥ 1e-4."""
    model = build_model(scene_with_passes())
    streaming = native.streaming_integrator(model.scene.run.time_step)
    context, (x_stream, v_stream) = run(model, streaming, 10, 37, platform)
    _, (x_verlet, v_verlet) = run(model, openmm.VerletIntegrator(model.scene.run.time_step), 10, 37, platform)
    n = model.scene.n_particles
    assert streaming.usesStreaming() and 0 < streaming.getNumForcedParticles() < streaming.getNumActiveParticles() < n
    assert np.abs(x_stream - x_verlet).max() < 1e-9
    assert np.abs(v_stream - v_verlet).max() < 1e-8


@pytest.mark.parametrize("geometry", ["slab", "sphere"])
def test_no_inactive_particle_ever_reaches_a_force(geometry):
    """Debug mode checks every inactive particle at every step (at its streamed position) against w > 0
    and the buffer: 3,000 steps (100 collisions, 200 passes) without one violation, with most particles
    inactive (so the count is taken over ~10^6 particle-steps) and the thermostat passes rescaling drifting
    particles near the region."""
    scene = scene_with_passes(steps=3000)
    if geometry == "sphere":
        scene = make_scene(box=(4.9, 4.9, 4.9), backend="native").replace(
            geometry=SphereGeometry(0.35, 0.7), collision=scene.collision)
    model = build_model(scene)
    integrator = native.streaming_integrator(scene.run.time_step, momentum_removal=True, debug_checks=True)
    context = context_of(model, integrator, "CPU")
    inactive = []
    for _ in range(30):
        integrator.step(100)
        inactive.append(scene.n_particles - integrator.getNumActiveParticles())
    assert integrator.getNumViolations() == 0
    assert min(inactive) > 0.3 * scene.n_particles  # the check had particles to check
    assert integrator.getNumSelections() >= 100  # one per collision at least


def test_momentum_is_zeroed_at_collisions_and_kept_without_buffer():
    """The buffer force's net impulse drifts the momentum between collisions; the integrator zeroes it at
    every collision step (after the collision), so at a step count k·30 it is rounding (1e-9 of Σ m|v|).
    Without momentum removal, a scene without a buffer force (LJ and collisions only, both pair- and
    cell-conserving) keeps its initial momentum to the same rounding."""
    model = build_model(scene_with_passes())
    masses = model.masses
    integrator = native.streaming_integrator(model.scene.run.time_step, momentum_removal=True)
    context = context_of(model, integrator, "CPU")
    scale = masses @ np.linalg.norm(state_arrays(context)[1], axis=1)
    for _ in range(4):
        integrator.step(30)  # ends at a collision step: the next call collides first
        integrator.step(1)
        assert np.abs(momentum(context, masses)).max() < 1e-9 * scale
    no_buffer = build_model(make_scene(box=(9.8, 2.1, 2.1), backend="native", buffer_width=0.0, atomistic_width=1.4))
    assert no_buffer.buffer_force is None and no_buffer.streaming
    integrator = no_buffer.integrator()
    assert not integrator.getMomentumRemoval()
    context = context_of(no_buffer, integrator, "CPU")
    start = momentum(context, no_buffer.masses)
    integrator.step(200)
    scale = no_buffer.masses @ np.linalg.norm(state_arrays(context)[1], axis=1)
    assert integrator.getNumActiveParticles() < no_buffer.scene.n_particles
    assert np.abs(momentum(context, no_buffer.masses) - start).max() < 1e-9 * scale


def test_where_calls_end_does_not_change_the_trajectory():
    """Every particle is current when step() returns, yet a call that finds the Context as the last one left
    it continues the straight flights from their anchors: 10 calls of 37 steps equal one call of 370 bit for
    bit (Reference); velocities changed from Python make the next call select afresh."""
    model = build_model(scene_with_passes())
    chunked, single = model.integrator(), model.integrator()
    context_chunked, (x_chunked, v_chunked) = run(model, chunked, 10, 37)
    context_single, (x_single, v_single) = run(model, single, 1, 370)
    np.testing.assert_array_equal(x_chunked, x_single)
    np.testing.assert_array_equal(v_chunked, v_single)
    assert chunked.getNumSelections() == single.getNumSelections()  # no selection at a call's start
    selections = single.getNumSelections()
    context_single.setVelocities(1.01 * v_single)
    single.step(5)
    assert single.getNumSelections() == selections + 1


def test_reference_restart_from_a_checkpoint_is_bit_exact():
    """A checkpoint taken between collisions (step 45) holds, besides the Context's state, the integrator's
    anchors and sets: the continuation equals the uninterrupted run bit for bit."""
    model = build_model(scene_with_passes())
    integrator = model.integrator()
    context = context_of(model, integrator)
    integrator.step(45)
    checkpoint = context.createCheckpoint()
    integrator.step(50)
    first = state_arrays(context)
    context.loadCheckpoint(checkpoint)
    integrator.step(50)
    second = state_arrays(context)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    assert integrator.getNumActiveParticles() < model.scene.n_particles


def test_xml_round_trip_keeps_every_setting_and_the_trajectory():
    integrator = native.streaming_integrator(0.004, momentum_removal=True, reach_margin=0.03, debug_checks=True)
    integrator.setIntegrationForceGroups(5)
    copy = native.as_native(openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(integrator)))
    assert copy.getStepSize().value_in_unit(unit.picosecond) == 0.004 and copy.getReachMargin() == 0.03
    assert copy.getMomentumRemoval() and copy.getDebugChecks() and copy.getIntegrationForceGroups() == 5
    model = build_model(scene_with_passes())
    original = model.integrator()
    clone = native.as_native(openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(original)))
    np.testing.assert_array_equal(run(model, original, 2, 40)[1][0], run(model, clone, 2, 40)[1][0])


def test_a_foreign_force_or_per_particle_weights_integrate_every_particle():
    """A force the integrator does not know (here a CMMotionRemover) may act anywhere: every particle is
    then active and the Context evaluates the forces; results stay VerletIntegrator's to the last bit."""
    model = build_model(scene_with_passes())
    system = openmm.XmlSerializer.clone(model.system)
    system.addForce(openmm.CMMotionRemover(1))
    results = []
    for integrator in (native.streaming_integrator(model.scene.run.time_step),
                       openmm.VerletIntegrator(model.scene.run.time_step)):
        context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("Reference"))
        context.setPositions(model.positions)
        context.setVelocities(model.velocities)
        integrator.step(40)
        results.append(state_arrays(context))
        if hasattr(integrator, "usesStreaming"):
            assert not integrator.usesStreaming()
    np.testing.assert_array_equal(results[0][0], results[1][0])


def test_region_moved_between_calls_is_honoured():
    """set_region between step() calls: the next call selects against the new region, so no particle is
    inactive inside it (debug count stays zero) and the run equals VerletIntegrator's to rounding."""
    from openmm_mpc.run.region import set_region
    results = []
    for streaming in (True, False):
        scene = scene_with_passes()
        model = build_model(scene)  # set_region acts on the model's own forces: one model per run
        integrator = native.streaming_integrator(scene.run.time_step, debug_checks=True) if streaming else \
            openmm.VerletIntegrator(scene.run.time_step)
        simulation = openmm.app.Simulation(model.topology, model.system, integrator,
                                           openmm.Platform.getPlatformByName("Reference"))
        simulation.context.setPositions(model.positions)
        simulation.context.setVelocities(model.velocities)
        simulation.step(60)
        set_region(model, simulation, scene.geometry.replace(center=scene.geometry.center + 1.4))
        simulation.step(60)
        results.append(state_arrays(simulation.context))
        if streaming:
            assert integrator.getNumViolations() == 0 and integrator.usesStreaming()
    assert np.abs(results[0][0] - results[1][0]).max() < 1e-9


def test_the_model_streams_by_default_and_the_switch_restores_verlet():
    streaming = build_model(scene_with_passes())
    plain = build_model(scene_with_passes(mpc_streaming=False))
    assert streaming.streaming and isinstance(streaming.integrator(), native.MPCStreamingIntegrator)
    assert streaming.integrator().getMomentumRemoval() and streaming.momentum_remover is None
    assert not plain.streaming and isinstance(plain.integrator(), openmm.VerletIntegrator)
    assert plain.momentum_remover is not None
    assert not build_model(make_scene(backend="reference")).streaming
    scene = scene_with_passes(mpc_streaming=False)
    assert type(scene).from_dict(scene.to_dict()).run.mpc_streaming is False


def test_profiles_agree_with_the_every_step_integration():
    """The default-scene physics with both integrations from the same start, 4,000 steps each (CPU): the
    mean kinetic temperature and density of the MPC region and of the w > 0 region agree within 4
    combined standard errors (20 blocks of 200 steps; the runs decorrelate within ~1 ps, so the blocks
    are about independent). The two differ in how the buffer's impulse is removed (every step over all
    particles, or at each collision), a velocity shift of F_net·Δt/M ~ 1e-5 nm/ps: far below that noise."""
    means = {}
    for streaming in (True, False):
        scene = scene_with_passes(mpc_streaming=streaming)
        model = build_model(scene)
        simulation = model.create_simulation("CPU")
        simulation.step(600)
        blocks = []
        for _ in range(20):
            simulation.step(200)
            x, v = state_arrays(simulation.context)
            w = scene.geometry.switching_weight(x, scene.box.lengths)
            kinetic = model.masses[:, None] * v**2 / (3 * 0.0083144626)
            blocks.append([kinetic[w == 0].sum() / np.sum(w == 0), kinetic[w > 0].sum() / np.sum(w > 0),
                           np.sum(w == 0), np.sum(w > 0)])
        means[streaming] = np.array(blocks)
    for column, name in enumerate(["T_mpc", "T_atomistic", "n_mpc", "n_atomistic"]):
        a, b = means[True][:, column], means[False][:, column]
        error = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
        assert abs(a.mean() - b.mean()) < 4 * error + 1e-12, (name, a.mean(), b.mean(), error)


def test_a_platform_without_the_kernel_gets_the_every_step_integration(monkeypatch):
    """Where the platform has no streaming kernel (CUDA, OpenCL: here the Reference platform declared so),
    create_simulation falls back to VerletIntegrator and adds the CMMotionRemover that the buffer needs."""
    import openmm_mpc.model
    model = build_model(scene_with_passes())
    monkeypatch.setattr(openmm_mpc.model, "STREAMING_PLATFORMS", ("CPU",))
    simulation = model.create_simulation("Reference")
    assert isinstance(simulation.integrator, openmm.VerletIntegrator) and not model.streaming
    assert sum(isinstance(f, openmm.CMMotionRemover) for f in model.system.getForces()) == 1
    simulation.step(3)
