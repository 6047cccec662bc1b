"""The body force (a scene part applied as velocity kicks): its validation, its TOML form, the momentum
it gives, and the steady shear flow its cosine drives in a pure-MPC box."""

import numpy as np
import pytest
from openmm import unit

import openmm_mpc
from openmm_mpc import BodyForce, MBSThermostat, PeriodicBox, SlabGeometry, SRDCollision, StatePoint
from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY
from openmm_mpc.backends import native
from openmm_mpc.model import build_model
from openmm_mpc.run.body_force import BodyForceKick
from openmm_mpc.transport.analytic import srd_transport
from openmm_mpc.transport.campaigns.calibration import pure_mpc_cube
from openmm_mpc.transport.campaigns.shear import forced_amplitude, kinematic_viscosity_from_forced_amplitude
from openmm_mpc.transport.matching import SEED_VISCOSITY_PA_S

BACKENDS = ["reference"] + (["native"] if native.is_available() else [])


def test_body_force_validates_each_field_by_name():
    assert BodyForce(0.002 * unit.nanometer / unit.picosecond**2, "cosine").acceleration == pytest.approx(0.002)
    assert BodyForce(-1e-3).profile == "constant" and BodyForce(-1e-3).interval is None
    for arguments, error, name in (((0.0,), ValueError, "acceleration"), ((float("nan"),), ValueError, "acceleration"),
                                   (("fast",), TypeError, "acceleration"), ((1e-3, "sine"), ValueError, "profile"),
                                   ((1e-3, "cosine", 0), ValueError, "interval"),
                                   ((1e-3, "cosine", 2.5), (TypeError, ValueError), "interval")):
        with pytest.raises(error, match=f"^{name}"):
            BodyForce(*arguments)
    with pytest.raises(TypeError, match="^body_force"):
        openmm_mpc.Scene.default().replace(body_force="cosine")


def test_a_constant_body_force_is_refused_where_the_buffer_removes_the_momentum():
    with pytest.raises(ValueError, match="^body_force.profile: a constant acceleration in a scene with a buffer"):
        openmm_mpc.Scene.default().replace(body_force=BodyForce(1e-3))
    scene = openmm_mpc.Scene.default().replace(body_force=BodyForce(1e-3, "cosine"))
    assert scene.body_force.kick_interval(scene) == scene.collision.collision_interval == 28


def test_body_force_round_trips_through_toml(tmp_path):
    scene = openmm_mpc.Scene.default().replace(body_force=BodyForce(0.0025, "cosine", interval=10))
    path = tmp_path / "scene.toml"
    scene.to_toml(path)
    assert "[body_force]" in path.read_text() and "acceleration_nm_per_ps2 = 0.0025" in path.read_text()
    assert openmm_mpc.Scene.from_toml(path) == scene
    assert "body_force" not in openmm_mpc.Scene.default().to_dict()
    with pytest.raises(ValueError, match="body_force: unknown keys"):
        openmm_mpc.Scene.from_dict({**scene.to_dict(), "body_force": {"acceleration_nm_per_ps2": 1e-3, "axis": "x"}})


def test_the_kick_is_the_impulse_of_the_acceleration_over_its_interval():
    force = BodyForce(0.004, "cosine")
    positions = np.array([[0.0, 1.0, 2.0], [2.8, 0.0, 0.0], [5.6, 3.0, 1.0]])
    velocities = np.arange(9.0).reshape(3, 3)
    kicked = force.kick(positions, velocities, (11.2, 3.5, 3.5), 0.3)
    np.testing.assert_allclose(kicked[:, 1] - velocities[:, 1], 0.004 * 0.3 * np.array([1.0, 0.0, -1.0]), atol=1e-17)
    np.testing.assert_array_equal(kicked[:, [0, 2]], velocities[:, [0, 2]])
    assert velocities[0, 1] == 1.0  # not changed in place


@pytest.mark.parametrize("backend", BACKENDS)
def test_constant_acceleration_gives_the_pure_mpc_box_n_m_a_of_momentum_per_unit_time(backend):
    """A pure-MPC box (4 cells, 325 particles) under a = 0.01 nm/ps², kicked every collision (0.28 ps)
    for 40 collisions. Nothing else changes the total momentum (collisions and the MBS thermostat
    conserve it cell by cell, free streaming does not touch it), so P_y must be N m a t, with t the
    kicks' total time, to the rounding of N double-precision velocities (relative 1e-9, a million times
    the rounding of a sum of 325 terms) and P_x, P_z must stay at their start (zero, to rounding)."""
    scene = pure_mpc_cube(openmm_mpc.Scene.default(), 4, backend=backend)
    scene = scene.replace(body_force=BodyForce(0.01))
    model = build_model(scene)
    simulation = model.create_simulation("Reference" if backend == "reference" else "CPU")
    interval = scene.body_force.kick_interval(scene)
    assert interval == 1 and model.body_force_reporter in simulation.reporters
    simulation.step(40)
    velocities = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True)
    momentum = (model.masses[:, None] * velocities.value_in_unit(unit.nanometer / unit.picosecond)).sum(0)
    elapsed = model.body_force_reporter.kicks * interval * scene.run.time_step
    assert model.body_force_reporter.kicks == 40 and elapsed == pytest.approx(40 * 0.28)
    expected = model.masses.sum() * 0.01 * elapsed
    assert momentum[1] == pytest.approx(expected, rel=1e-9)
    assert np.all(np.abs(momentum[[0, 2]]) < 1e-9 * expected)


class AmplitudeProbe:
    """Reporter after the kick's, at its steps: 2 ⟨v_y cos kx⟩ from the state before the kick."""

    def __init__(self, wave_number, interval):
        self.wave_number, self.interval, self.values = wave_number, interval, []

    def describeNextReport(self, simulation):
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions", "velocities"]}

    def report(self, simulation, state):
        x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[:, 0]
        v_y = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)[:, 1]
        self.values.append(2.0 * np.mean(v_y * np.cos(self.wave_number * x)))


def test_cosine_body_force_drives_the_homogeneous_shear_amplitude_of_the_mpc_viscosity():
    """The cosine drive in a pure-MPC box settles at U = A ρ L² / (4π² η) (averaged between kicks; just
    before a kick, :func:`forced_amplitude`). Box: the λ/a = 0.5 set (M = 10, Δt = 2 ps, α = 130°) in
    6 cells (4.2 nm, 2,160 particles), where periodic forcing measured ν within 1–1.5% of the SRD
    formula over three seeds (tests/test_transport.py). A is chosen for U ≈ 0.15 √(k_B T/m). After
    10 decay times the amplitude over 2,000 collisions must match the formula's prediction within
    5% (the formula's measured agreement, doubled) plus 3 block errors, the block error being below
    3% (three seeds at 1,000 collisions: 0.7–2.7%); and the ν it implies must be the formula's to the same
    tolerance (its relative error is (1 − e^{−x})/x < 1 times U's, x = ν k² τ). Three seeds gave
    U/U_pred = 0.999, 0.998, 1.012."""
    scene = openmm_mpc.Scene.default().replace(
        state=StatePoint(150.0, 10 / 0.7**3), box=PeriodicBox(4.2, 4.2, 4.2), geometry=SlabGeometry(0.0, 0.0),
        collision=SRDCollision(0.7, 200, 130 * unit.degree, MBSThermostat(150.0)))
    analytic = srd_transport(0.7, 2.0, 130 * unit.degree, 10, 39.948, 150).kinematic_viscosity
    fast = pure_mpc_cube(scene, 6)
    wave_number, interval = 2 * np.pi / 4.2, fast.run.time_step
    thermal = np.sqrt(fast.kT / fast.lennard_jones.mass)
    acceleration = 0.15 * thermal * analytic * wave_number**2
    model = build_model(fast.replace(body_force=BodyForce(acceleration, "cosine")))
    simulation = model.create_simulation()
    probe = AmplitudeProbe(wave_number, 1)
    transient = int(np.ceil(10 / (analytic * wave_number**2 * interval)))
    simulation.step(transient)
    simulation.reporters.append(probe)
    simulation.step(2000)
    blocks = np.array(probe.values).reshape(5, -1).mean(1)
    amplitude, error = blocks.mean(), blocks.std(ddof=1) / np.sqrt(5)
    predicted = forced_amplitude(acceleration, analytic, wave_number, interval)
    assert model.n_particles == 2160 and error < 0.03 * amplitude
    assert abs(amplitude / predicted - 1) < 0.05 + 3 * error / predicted
    # Averaged between kicks it is the continuous force's A/(ν k²); before a kick 1 − ν k² τ / 2 lower.
    decay = analytic * wave_number**2 * interval
    assert predicted == pytest.approx(acceleration / (analytic * wave_number**2) * decay / np.expm1(decay), rel=1e-12)
    nu = kinematic_viscosity_from_forced_amplitude(amplitude, acceleration, interval, wave_number)
    assert abs(nu / analytic - 1) < 0.05 + 3 * error / amplitude


def test_kick_reporter_takes_only_a_body_force():
    with pytest.raises(TypeError, match="^body_force"):
        BodyForceKick("cosine", (1.0, 1.0, 1.0), 1, 0.01)
    with pytest.raises(ValueError, match="^interval"):
        BodyForceKick(BodyForce(1e-3), (1.0, 1.0, 1.0), 0, 0.01)


@pytest.mark.skipif(not native.is_available(), reason="the native plugin (streaming integrator) is not built here")
def test_cosine_kicks_keep_the_streaming_integrator_of_the_coupled_scene():
    """The default coupled scene with a cosine drive: the streaming integrator must still stream (a
    kick is not a force it does not know), and select its sets as often as without the drive, give or
    take the first kick (kicks fall on collision steps, where it selects anyway; compared with the
    thermostat passes off, since a pass reselects when it changes an active particle, which depends
    on the trajectory: with them, 28 steps per collision, the drive gave 19 selections against 16 and,
    at 30 steps, 12 against 13); and after 10 kicks of A τ = 0.01 nm/ps from the start
    the flow amplitude must have grown by A τ Σ_{j<10} λ^j (λ = e^{−ν k² τ}, the target ν), within
    3√2 times the amplitude's thermal noise √(kT/m)·√(2/N) (0.0044 nm/ps: the start's and the end's)
    plus 5% (ν of the LJ slab and the MPC fluid differ by a few percent from the target)."""
    default = openmm_mpc.Scene.default()
    tau = default.collision.collision_interval * default.run.time_step
    scene = default.replace(body_force=BodyForce(0.01 / tau, "cosine"), platform="CPU", threads=1)
    model = build_model(scene)
    simulation = model.create_simulation()
    assert model.streaming
    wave_number = 2 * np.pi / scene.box.x

    def amplitude():
        state = simulation.context.getState(getPositions=True, getVelocities=True)
        x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[:, 0]
        v_y = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)[:, 1]
        return 2.0 * np.mean(v_y * np.cos(wave_number * x))

    start = amplitude()
    simulation.step(300)
    integrator = native.as_native(simulation.integrator)
    assert integrator.usesStreaming() and integrator.getNumActiveParticles() < model.n_particles
    assert model.body_force_reporter.kicks == 10
    no_passes = scene.replace(collision=scene.collision.replace(
        thermostat=scene.collision.thermostat.replace(passes_between_collisions=0)))
    selections = []
    for body_force in (scene.body_force, None):
        run = build_model(no_passes.replace(body_force=body_force)).create_simulation()
        run.step(300)
        selections.append(native.as_native(run.integrator).getNumSelections())
    assert selections[0] <= selections[1] + 1, selections
    target_nu = SEED_VISCOSITY_PA_S / PASCAL_SECOND_PER_MD_VISCOSITY / (
        scene.state.number_density * scene.lennard_jones.mass)
    decay = np.exp(-target_nu * wave_number**2 * tau)
    expected = 0.01 * np.sum(decay ** np.arange(10)) + start * decay**10
    noise = np.sqrt(scene.kT / scene.lennard_jones.mass) * np.sqrt(2.0 / model.n_particles)
    assert abs(amplitude() - expected) < 3 * np.sqrt(2) * noise + 0.05 * expected


def test_steady_shear_profile_of_a_uniform_fluid_is_the_homogeneous_cosine_and_a_step_in_eta_kinks_it():
    """Uniform η: u = (A ρ / (η k²)) cos kx to the trapezoid rule's error ((k dx)²/12 ≈ 3e-7 relative on
    4,000 points). A step in η in the middle of the box: the stress η u' stays continuous, so u' jumps
    by the viscosities' ratio there, and u is periodic with zero mean."""
    from openmm_mpc.transport.campaigns.shear import steady_shear_profile

    length, points = 11.2, 4000
    x = np.arange(points) * length / points
    k = 2 * np.pi / length
    uniform = steady_shear_profile(x, np.full(points, 100.0), 800.0, 1e-3, length)
    np.testing.assert_allclose(uniform, 800.0 * 1e-3 / (100.0 * k**2) * np.cos(k * x), atol=1e-6 * 0.08)
    eta = np.where(np.abs(x - length / 2) < 1.0, 50.0, 100.0)
    stepped = steady_shear_profile(x, eta, 800.0, 1e-3, length)
    slope = np.gradient(stepped, x)
    inside, outside = np.searchsorted(x, length / 2 + 0.99), np.searchsorted(x, length / 2 + 1.01)
    assert slope[inside] / slope[outside] == pytest.approx(2.0, rel=0.02)
    assert abs(stepped.mean()) < 1e-12 and abs(stepped[0] - stepped[-1]) < 1e-4 * np.abs(stepped).max()
    with pytest.raises(ValueError, match="^viscosity"):
        steady_shear_profile(x, -eta, 800.0, 1e-3, length)
