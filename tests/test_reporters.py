"""ProfileReporter: the profiles it returns for a state whose profiles are known exactly."""

import types

import numpy as np
import pytest
from openmm import unit

from openmm_mpc import ConstantIdentity, ProfileReporter, build_model
from openmm_mpc._units import BOLTZMANN
from conftest import make_scene


def fake_state(positions, velocities):
    return types.SimpleNamespace(
        getPositions=lambda asNumpy: positions * unit.nanometer,
        getVelocities=lambda asNumpy: velocities * unit.nanometer / unit.picosecond)


def layered_state(model, n_bins, speed):
    """Particles spread evenly over the bins (same count in each), all with speed ``speed`` nm/ps."""
    box = np.array(model.scene.box.lengths)
    n = model.scene.n_particles
    rng = np.random.default_rng(3)
    per_bin = n // n_bins
    bins = np.repeat(np.arange(n_bins), per_bin)
    bins = np.concatenate([bins, np.arange(n - bins.size)])  # the remainder, one each in the first bins
    width = box[0] / n_bins
    positions = np.column_stack([(bins + rng.uniform(0.05, 0.95, n)) * width,
                                 rng.uniform(0, box[1], n), rng.uniform(0, box[2], n)])
    directions = rng.normal(size=(n, 3))
    velocities = speed * directions / np.linalg.norm(directions, axis=1)[:, None]
    return positions, velocities, np.bincount(bins, minlength=n_bins)


def test_profiles_of_a_known_state_are_exact():
    model = build_model(make_scene())
    n_bins = 7
    reporter = ProfileReporter(model, 10, n_bins=n_bins)
    speed = 0.3
    positions, velocities, counts = layered_state(model, n_bins, speed)
    simulation = types.SimpleNamespace(currentStep=10)
    for _ in range(3):
        reporter.report(simulation, fake_state(positions, velocities))
    profiles = reporter.profiles()
    box = model.scene.box.lengths
    bin_volume = box[0] / n_bins * box[1] * box[2]
    # Exact up to rounding: every count is known, every particle has m v² = m speed².
    np.testing.assert_allclose(profiles["number_density_nm3"], counts / bin_volume, rtol=1e-12, atol=0)
    expected_temperature = model.scene.lennard_jones.mass * speed**2 / (3 * BOLTZMANN)
    np.testing.assert_allclose(profiles["temperature_K"], expected_temperature, rtol=1e-12, atol=0)
    # The same state three times: no spread.
    np.testing.assert_array_equal(profiles["number_density_error"], 0.0)
    # Mean w of each bin is the mean of w(x) over its particles (position identity).
    bins = np.minimum((positions[:, 0] / box[0] * n_bins).astype(int), n_bins - 1)
    w = model.scene.geometry.switching_weight(positions, box)
    np.testing.assert_allclose(profiles["mean_weight"], np.bincount(bins, w) / np.bincount(bins), rtol=1e-12, atol=0)


def test_mean_weight_uses_per_particle_identity():
    model = build_model(make_scene(identity=ConstantIdentity(0.25)))
    reporter = ProfileReporter(model, 5, n_bins=4)
    positions, velocities, _ = layered_state(model, 4, 0.2)
    reporter.report(types.SimpleNamespace(currentStep=5), fake_state(positions, velocities))
    np.testing.assert_array_equal(reporter.profiles()["mean_weight"], 0.25)


def test_samples_before_start_step_are_skipped_and_blocks_need_samples():
    model = build_model(make_scene())
    reporter = ProfileReporter(model, 10, n_bins=5, start_step=20)
    positions, velocities, _ = layered_state(model, 5, 0.2)
    for step in (10, 20, 30):
        reporter.report(types.SimpleNamespace(currentStep=step), fake_state(positions, velocities))
    assert reporter.n_samples == 2
    with pytest.raises(ValueError, match="^n_blocks:"):
        reporter.profiles(n_blocks=3)
    with pytest.raises(ValueError, match="^report_interval:"):
        ProfileReporter(model, 0)
