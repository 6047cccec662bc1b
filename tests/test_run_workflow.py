"""The run workflow called directly: stepping to checkpoints, resume, the trajectory, the summary, the guard."""

import json
import re

import mdtraj
import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import Scene, build_model
from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.backends.reference.collision import collide
from openmm_mpc.run.checkpoint import step_with_checkpoints
from openmm_mpc.run.record import CHECKPOINT_FILE
from openmm_mpc.run.guard import InstabilityError
from openmm_mpc.run.summary import profile_summary
from openmm_mpc.run.trajectory import open_trajectory, truncate_trajectory
from openmm_mpc.run.workflow import profile_start_step, run_scene
from conftest import make_scene

VELOCITY = unit.nanometer / unit.picosecond


class CountingSimulation:
    """Stands in for a Simulation: only the step count and the chunks it was stepped in."""

    def __init__(self, step):
        self.currentStep = step
        self.chunks = []

    def step(self, steps):
        self.chunks.append(steps)
        self.currentStep += steps


def test_checkpoints_fall_on_multiples_of_the_interval_counted_from_step_zero():
    """Resumed at step 37 with checkpoints every 30 steps, to 100: chunks end at 60 and 90, then
    the remaining 10 steps; a checkpoint at 60 and 90 only (100 is not a multiple of 30)."""
    simulation = CountingSimulation(37)
    saved = []
    step_with_checkpoints(simulation, 100, 30, lambda: saved.append(simulation.currentStep))
    assert simulation.chunks == [23, 30, 10] and saved == [60, 90] and simulation.currentStep == 100
    plain = CountingSimulation(0)
    step_with_checkpoints(plain, 100)  # no interval: one chunk, nothing saved
    assert plain.chunks == [100]
    with pytest.raises(ValueError, match="checkpoint_every"):
        step_with_checkpoints(CountingSimulation(0), 10, -3, lambda: None)


def test_a_checkpoint_holds_the_state_after_the_driver_acted_at_its_step():
    """Pure MPC, collisions every 30 steps: checkpoints at 15, 30, 45 see 0, 1, 1 collisions (the
    one of step 30 done before the checkpoint of step 30), and the velocities saved at 30 are the
    collision of index 1 applied to the state streamed from step 29 (no forces: the streaming is
    exact, so rounding only, < 1e-10 nm/ps), a change of ~0.1 nm/ps from the velocities before it."""
    scene = make_scene(box=(4.2, 2.8, 2.8), atomistic_width=0.0, buffer_width=0.0, platform="Reference")
    model = build_model(scene)
    simulation = model.create_simulation()
    saved = []

    def save():
        state = simulation.context.getState(getVelocities=True)
        saved.append((simulation.currentStep, model.driver.collision_count,
                      state.getVelocities(asNumpy=True).value_in_unit(VELOCITY)))
    step_with_checkpoints(simulation, 45, 15, save)
    assert [(step, count) for step, count, _ in saved] == [(15, 0), (30, 1), (45, 1)]
    before = build_model(scene).create_simulation()
    before.step(29)
    state = before.context.getState(getPositions=True, getVelocities=True)
    velocities = state.getVelocities(asNumpy=True).value_in_unit(VELOCITY)
    streamed = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer) + velocities * scene.run.time_step
    expected, _ = collide(streamed, velocities, model.masses, scene.box.lengths, scene.collision, scene.run.seed, 1,
                          geometry=scene.geometry, kT=scene.kT)
    assert np.abs(saved[1][2] - expected).max() < 1e-10
    assert np.abs(saved[1][2] - velocities).max() > 0.05


def test_resume_continues_to_the_requested_total_and_appends_the_frames(tmp_path):
    """30 steps with a checkpoint at 30, then resumed to 60: the summary counts 60 steps (0.6 ps at
    0.01 ps), the trajectory has 60/10 = 6 frames, the same as a straight 60-step run's, bit for bit."""
    scene = make_scene(platform="Reference", steps=60, report_interval=10)
    straight = run_scene(scene, str(tmp_path / "straight"))
    out = str(tmp_path / "split")
    first = run_scene(scene.replace(steps=30), out, checkpoint_every=30)
    assert first["resumed_from_step"] is None
    with np.load(tmp_path / "split" / CHECKPOINT_FILE) as arrays:
        assert int(arrays["step"]) == 30
    resumed = run_scene(scene, out, resume=True)
    assert resumed["resumed_from_step"] == 30 and resumed["steps"] == 60
    assert resumed["simulated_time_ps"] == pytest.approx(60 * scene.run.time_step, rel=1e-12)
    assert resumed["collision_count"] == straight["collision_count"] == 2
    frames = [mdtraj.load(str(tmp_path / name / "trajectory.h5")) for name in ("straight", "split")]
    assert frames[0].n_frames == frames[1].n_frames == 6
    assert np.array_equal(frames[0].xyz, frames[1].xyz)


def test_resume_without_a_checkpoint_names_the_missing_file(tmp_path):
    scene = make_scene(steps=20)
    with pytest.raises(ValueError, match="resume: no checkpoint file"):
        run_scene(scene, str(tmp_path / "run"), resume=True)


def test_a_resumed_trajectory_is_cut_back_to_the_checkpoint(tmp_path):
    """A run killed at step 70 after its checkpoint at 40 wrote 7 frames (every 10 steps); resuming
    from 40 keeps 40/10 = 4 of them and appends from there."""
    scene = make_scene(steps=70, report_interval=10)
    model = build_model(scene)
    simulation = model.create_simulation()
    path = str(tmp_path / "trajectory.h5")
    reporter = open_trajectory(path, 10)
    simulation.reporters.append(reporter)
    simulation.step(70)
    reporter.close()
    assert mdtraj.load(path).n_frames == 7
    truncate_trajectory(path, 40 // 10)
    assert mdtraj.load(path).n_frames == 4
    truncate_trajectory(str(tmp_path / "missing.h5"), 4)  # nothing written yet: nothing to cut
    simulation.reporters[-1] = appended = open_trajectory(path, 10, start_step=40)
    simulation.step(10)
    appended.close()
    assert mdtraj.load(path).n_frames == 5


def test_summary_of_a_run_without_the_buffer_force(tmp_path):
    """100 steps, profiles every 10 from step 100 // 5 = 20 on: 9 samples; the density profile
    integrates to N particles (to rounding); without the buffer force (an external field) the
    momentum is conserved to rounding, ≪ 1e-6 thermal momenta."""
    scene = make_scene(steps=100, report_interval=10)
    summary = run_scene(scene, str(tmp_path / "run"))
    written = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert written["steps"] == summary["steps"] == 100 and summary["profile_start_step"] == profile_start_step(100) == 20
    assert summary["profile_samples"] == 9
    assert summary["simulated_time_ps"] == pytest.approx(1.0, rel=1e-12)
    bin_volume = scene.box.volume / len(summary["density_profile"]["x_nm"])
    assert np.sum(summary["density_profile"]["number_density_nm3"]) * bin_volume == pytest.approx(scene.n_particles,
                                                                                                   rel=1e-12)
    assert summary["momentum_drift_thermal_momenta"] < 1e-6
    assert 0 <= summary["max_density_deviation_fraction"] < 1 and 0 <= summary["max_temperature_deviation_fraction"] < 1
    assert summary["collision_count"] == 100 // scene.collision.collision_interval
    for key in ("wall_seconds", "steps_per_second", "backend", "platform", "temperature_profile",
                "potential_energy_kJ_per_mol", "kinetic_energy_kJ_per_mol"):
        assert summary[key] is not None, key
    for name in ("profiles.png", "scene.toml", "final_state.xml", "trajectory.h5"):
        assert (tmp_path / "run" / name).stat().st_size > 0, name
    with mdtraj.formats.HDF5TrajectoryFile(str(tmp_path / "run" / "trajectory.h5")) as handle:
        frames = handle.read()
    assert frames.velocities.shape == (100 // 10, scene.n_particles, 3) and np.all(np.isfinite(frames.velocities))
    assert Scene.from_toml(str(tmp_path / "run" / "scene.toml")) == scene
    state = openmm.XmlSerializer.deserialize((tmp_path / "run" / "final_state.xml").read_text())
    assert state.getVelocities(asNumpy=True).shape == (scene.n_particles, 3)


def test_summary_without_profile_samples_has_no_deviations():
    profiles = ProfileReporter(build_model(make_scene()), 10)
    data = profile_summary(make_scene(), profiles)
    assert data["max_density_deviation_fraction"] is None and data["density_profile"] is None


def test_the_guard_stops_a_blow_up_and_keeps_the_last_good_state(tmp_path):
    """A 0.2 ps time step (20× the default) blows the LJ slab up within a few steps. With a frame
    every step the guard checks every min(report_interval, 100) = 1 step, so the last good state
    is the check one step before the one that failed."""
    scene = make_scene(steps=3000, report_interval=1, time_step=0.2)
    out = tmp_path / "run"
    with pytest.raises(InstabilityError) as stopped:
        run_scene(scene, str(out))
    message = str(stopped.value)
    bad = int(re.search(r"unstable at step (\d+)", message).group(1))
    good = int(re.search(r"last good state at step (\d+)", message).group(1))
    assert good == bad - 1 and bad < 3000
    assert "Likely cause" in message and "last_good_state.xml" in message
    state = openmm.XmlSerializer.deserialize((out / "last_good_state.xml").read_text())
    assert state.getStepCount() == good
    assert not (out / "summary.json").exists()
