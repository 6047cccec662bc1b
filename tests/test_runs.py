"""Whole runs in openmm.app.Simulation: pure MPC, coupled scenes, identity modes, profiles.

The run workflow (outputs, summary, checkpoints) is tested in test_run_workflow.py, the command
line in test_cli.py.
"""

import json

import mdtraj
import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import ConstantIdentity, ProfileReporter, RandomWalkIdentity, Scene, build_model
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.cli import main
from openmm_mpc.backends.reference.collision import collide
from conftest import make_scene

VELOCITY = unit.nanometer / unit.picosecond


def pure_mpc(thermostat, **run):
    return make_scene(box=(4.2, 2.8, 2.8), atomistic_width=0.0, buffer_width=0.0, thermostat=thermostat, **run)


def kinetic_temperature(velocities, masses):
    return np.sum(masses[:, None] * velocities**2) / (3 * len(masses) * BOLTZMANN)


def test_pure_mpc_builds_no_lj_and_collides_at_the_right_steps():
    scene = pure_mpc(thermostat=True)
    model = build_model(scene)
    assert model.lj_force is None and model.buffer_force is None and model.system.getNumForces() == 0
    simulation = model.create_simulation(platform="Reference")
    simulation.step(29)
    before = simulation.context.getState(getPositions=True, getVelocities=True)
    simulation.step(1)
    after = simulation.context.getState(getVelocities=True)
    positions = before.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    velocities = before.getVelocities(asNumpy=True).value_in_unit(VELOCITY)
    # No forces: one more free-streaming step, then the collision of index 1 on the streamed state.
    streamed = positions + velocities * scene.run.time_step
    expected, _ = collide(streamed, velocities, model.masses, scene.box.lengths, scene.collision, scene.run.seed, 1,
                          geometry=scene.geometry, kT=scene.kT)
    got = after.getVelocities(asNumpy=True).value_in_unit(VELOCITY)
    assert np.abs(got - expected).max() < 1e-10
    assert np.abs(got - velocities).max() > 0.05
    assert model.driver.collision_count == 1


def test_pure_mpc_thermostat_holds_the_temperature():
    """Start 1.5× too hot; the MBS thermostat brings the fluid to T and holds it within 1%."""
    scene = pure_mpc(thermostat=True)
    model = build_model(scene)
    simulation = model.create_simulation()
    simulation.context.setVelocities(model.velocities * np.sqrt(1.5))
    simulation.step(120)  # four collisions
    samples = []
    for _ in range(200):
        simulation.step(30)
        velocities = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(VELOCITY)
        samples.append(kinetic_temperature(velocities, model.masses))
    # One sample of ~650 particles fluctuates by sqrt(2/3N) ≈ 3%; the mean of 200 samples, one
    # collision apart and nearly independent, by ≈ 0.23%: 1% is > 4 standard errors.
    assert np.mean(samples) == pytest.approx(scene.state.temperature, rel=0.01)


def test_pure_mpc_without_thermostat_conserves_energy():
    scene = pure_mpc(thermostat=False)
    model = build_model(scene)
    simulation = model.create_simulation(platform="Reference")
    energy = lambda: simulation.context.getState(getEnergy=True).getKineticEnergy().value_in_unit(unit.kilojoule_per_mole)
    initial = energy()
    simulation.step(300)
    assert model.driver.collision_count == 10
    assert abs(energy() / initial - 1) < 1e-12


def test_momentum_is_conserved_in_a_coupled_run():
    scene = make_scene(platform="Reference")
    model = build_model(scene)
    simulation = model.create_simulation()
    momentum = lambda: np.sum(model.masses[:, None] * simulation.context.getState(getVelocities=True)
                              .getVelocities(asNumpy=True).value_in_unit(VELOCITY), axis=0)
    initial = momentum()
    simulation.step(120)
    thermal = np.sqrt(model.masses.sum() * scene.lennard_jones.mass * scene.kT)
    # Pair forces are antisymmetric and collisions conserve cell momentum: rounding only.
    assert np.linalg.norm(momentum() - initial) / thermal < 1e-10


@pytest.mark.parametrize("identity", [ConstantIdentity(0.5), RandomWalkIdentity(0.05, update_interval=5)])
def test_per_particle_identity_modes_run_and_keep_w_in_range(identity):
    scene = make_scene(identity=identity)
    model = build_model(scene)
    assert model.buffer_force is None
    simulation = model.create_simulation()
    initial = model.weights().copy()
    simulation.step(60)
    weights = model.weights()
    assert np.all((weights >= 0) & (weights <= 1))
    held = np.array([model.lj_force.getParticleParameters(i)[0] for i in range(scene.n_particles)])
    assert np.array_equal(held, weights)  # the force holds the driver's w
    if identity.mode == "constant":
        assert np.all(weights == 0.5)
    else:
        # 12 updates of σ = 0.05: the mean-square change is 12·0.05² unless reflected (smaller).
        msd = np.mean((weights - initial) ** 2)
        assert 0.5 * 12 * 0.05**2 < msd < 1.05 * 12 * 0.05**2
    state = simulation.context.getState(getEnergy=True)
    assert np.isfinite(state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole))


def test_random_walk_reflects_into_the_unit_interval():
    walk = RandomWalkIdentity(0.5)
    weights = np.linspace(0, 1, 5001)
    for index in range(20):
        weights = walk.advance(weights, 3, index)
        assert weights.min() >= 0.0 and weights.max() <= 1.0
    # Reflecting walls keep the uniform distribution stationary.
    assert abs(weights.mean() - 0.5) < 5 * np.sqrt(1 / 12 / 5001)


def test_weight_refresh_keeps_lj_weights_equal_to_w_of_x():
    scene = make_scene(platform="Reference")
    model = build_model(scene)
    simulation = model.create_simulation()
    simulation.step(7)
    x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    held = np.array([model.lj_force.getParticleParameters(i)[0] for i in range(scene.n_particles)])
    assert np.array_equal(held, scene.geometry.switching_weight(x, scene.box.lengths))


def test_profile_reporter_counts_every_particle():
    scene = make_scene()
    model = build_model(scene)
    simulation = model.create_simulation()
    # Every 7 steps: samples at 7, ..., 35, none at the collision step 30 (there the reporter gets the
    # state from before the driver's collision, the context the state after it).
    reporter = ProfileReporter(model, 7)
    simulation.reporters.append(reporter)
    temperatures = []
    for _ in range(5):
        simulation.step(7)
        velocities = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(VELOCITY)
        temperatures.append(kinetic_temperature(velocities, model.masses))
    profiles = reporter.profiles()
    assert reporter.n_samples == 5
    total = np.sum(profiles["number_density_nm3"]) * reporter.bin_volume
    assert total == pytest.approx(scene.n_particles, rel=1e-12)
    # Every bin holds particles (≈ 30 per bin and sample), and the bins' temperatures, weighted by their
    # particle counts, give back the kinetic temperature Σ m v²/(3 N k_B) of the whole box averaged over
    # the same five states (the same sums regrouped: rounding only, 1e-12).
    counts = profiles["number_density_nm3"] * reporter.bin_volume * reporter.n_samples
    assert np.all(counts > 0)
    assert np.sum(profiles["temperature_K"] * counts) / counts.sum() == pytest.approx(np.mean(temperatures), rel=1e-12)


def test_profile_reporter_block_errors_are_the_spread_of_block_means():
    """With n_blocks the error of each bin is std(block means)/√n_blocks, computed here by hand from
    the stored samples; the means do not change; a bad n_blocks names the parameter."""
    model = build_model(make_scene())
    simulation = model.create_simulation()
    reporter = ProfileReporter(model, 5)
    simulation.reporters.append(reporter)
    simulation.step(100)  # 20 samples: 4 blocks of 5
    plain, blocked = reporter.profiles(), reporter.profiles(n_blocks=4)
    np.testing.assert_array_equal(plain["number_density_nm3"], blocked["number_density_nm3"])
    counts = np.array(reporter.counts, dtype=float).reshape(4, 5, -1)
    block_density = counts.mean(1) / reporter.bin_volume
    expected = block_density.std(0, ddof=1) / 2.0
    np.testing.assert_allclose(blocked["number_density_error"], expected, rtol=1e-12)
    kinetic = np.array(reporter.twice_kinetic).reshape(4, 5, -1).sum(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        block_temperature = kinetic / (3 * BOLTZMANN * counts.sum(1))
    filled = np.all(counts.sum(1) > 0, axis=0)  # a bin empty in some block: the error uses the others
    assert filled.sum() > 10
    np.testing.assert_allclose(blocked["temperature_error"][filled], block_temperature[:, filled].std(0, ddof=1) / 2.0,
                               rtol=1e-12)
    with pytest.raises(ValueError, match="n_blocks"):
        reporter.profiles(n_blocks=21)


def test_cli_runs_default_scene_and_writes_every_output(tmp_path):
    out = tmp_path / "run"
    # Without the buffer force, so that momentum is conserved to rounding (the table is an external field).
    assert main(["run", "--steps", "200", "--out", str(out), "--report-interval", "20", "--backend", "reference",
                 "--no-buffer-force"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("n_particles", "steps", "simulated_time_ps", "wall_seconds", "steps_per_second", "backend", "platform",
                "density_profile", "temperature_profile", "max_density_deviation_fraction",
                "max_temperature_deviation_fraction", "momentum_drift_thermal_momenta"):
        assert summary[key] is not None, key
    assert summary["steps"] == 200 and summary["simulated_time_ps"] == pytest.approx(2.0)
    assert set(summary["density_profile"]) >= {"x_nm", "number_density_nm3"}
    assert set(summary["temperature_profile"]) >= {"x_nm", "temperature_K"}
    assert summary["momentum_drift_thermal_momenta"] < 1e-6
    # The profiles are means over the samples from step 40 on (9 of them): they hold every particle,
    # and the reported deviation is the largest one of that profile.
    default = Scene.default()
    density = np.array(summary["density_profile"]["number_density_nm3"])
    bin_volume = default.box.x / density.size * default.box.y * default.box.z
    assert summary["profile_samples"] == 9 and np.sum(density) * bin_volume == pytest.approx(default.n_particles, rel=1e-12)
    assert summary["max_density_deviation_fraction"] == pytest.approx(
        np.max(np.abs(density / default.state.number_density - 1)), rel=1e-12)
    # The energies are the final state's, and its kinetic temperature is the set T to within 10%: the
    # collisions of the MBS thermostat hold the MPC region (56% of the particles) at T, and the
    # rest (lattice melt, buffer heating) moves it by a few per cent in 2 ps (measured at the earlier
    # default, 150 K: 156 K); the equipartition noise of 3,288 particles is 1.4%. A kinetic energy in
    # wrong units or off by 2 fails.
    state = openmm.XmlSerializer.deserialize((out / "final_state.xml").read_text())
    assert summary["kinetic_energy_kJ_per_mol"] == state.getKineticEnergy().value_in_unit(unit.kilojoule_per_mole)
    assert summary["potential_energy_kJ_per_mol"] == state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)
    temperature = summary["kinetic_energy_kJ_per_mol"] / (1.5 * summary["n_particles"] * BOLTZMANN)
    assert temperature == pytest.approx(default.state.temperature, rel=0.1)
    # A dense LJ liquid is bound (≈ −5 ε per particle at ρ* = 0.8): the weighted LJ energy is negative.
    assert summary["potential_energy_kJ_per_mol"] < 0
    for name in ("profiles.png", "scene.toml", "final_state.xml", "trajectory.h5"):
        assert (out / name).stat().st_size > 0, name
    trajectory = mdtraj.load(str(out / "trajectory.h5"))
    assert trajectory.n_atoms == summary["n_particles"] and trajectory.n_frames == 10
    with mdtraj.formats.HDF5TrajectoryFile(str(out / "trajectory.h5")) as handle:
        frames = handle.read()
    assert frames.velocities.shape == (10, summary["n_particles"], 3) and np.all(np.isfinite(frames.velocities))
    assert state.getVelocities(asNumpy=True).shape == (summary["n_particles"], 3)


def test_pure_mpc_with_one_step_per_collision_equals_md_steps():
    """A pure-MPC scene streamed one step per collision is the same trajectory (rounding aside)."""
    import openmm_mpc
    from openmm_mpc.model import collision_step_scene

    # 4³ cells of 0.632 nm, 10 collisions of 28 steps.
    scene = openmm_mpc.Scene.default().replace(box=openmm_mpc.PeriodicBox(2.528, 2.528, 2.528),
                                               geometry=openmm_mpc.SlabGeometry(0.0, 0.0),
                                               identity=openmm_mpc.ConstantIdentity(0.0), steps=280)
    fast = collision_step_scene(scene)
    assert fast.run.time_step == pytest.approx(0.28) and fast.collision.collision_interval == 1 and fast.run.steps == 10
    states = []
    for each, steps in ((scene, 280), (fast, 10)):
        simulation = openmm_mpc.build_model(each).create_simulation()
        simulation.step(steps)
        state = simulation.context.getState(getPositions=True, getVelocities=True)
        states.append((state.getPositions(asNumpy=True)._value, state.getVelocities(asNumpy=True)._value))
    # Only the streaming sums' rounding differs (measured ~1e-13); one collision done differently
    # (a particle in another cell, another random number) would change velocities by ~0.1 nm/ps.
    assert np.max(np.abs(states[0][1] - states[1][1])) < 1e-9
    assert np.max(np.abs(states[0][0] - states[1][0])) < 1e-9
    with pytest.raises(ValueError, match="pure-MPC"):
        collision_step_scene(openmm_mpc.Scene.default())
    with pytest.raises(ValueError, match="run.steps"):
        collision_step_scene(scene.replace(steps=281))
