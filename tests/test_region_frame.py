"""What follows a region that moves or is resized during a run (issue 15): the profiles bin in the
region's frame, and a checkpoint keeps the region it was written with."""

import numpy as np
import pytest
from openmm import unit

from conftest import default_fluid_in_box
from openmm_mpc import PeriodicBox, Scene, SlabGeometry, SphereGeometry, build_model
from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.run.checkpoint import load_checkpoint, save_checkpoint

BOX = PeriodicBox(4.2, 4.2, 4.2)  # 6³ cells of 0.7 nm (conftest.default_fluid_in_box), 1,489 particles of the default fluid


def model_and_simulation(geometry, backend="reference"):
    model = build_model(default_fluid_in_box(BOX, geometry=geometry, backend=backend, platform="Reference",
                                                seed=4))
    return model, model.create_simulation()


def random_points(n=4000, seed=1):
    return np.random.default_rng(seed).uniform(0.0, 4.2, size=(n, 3))


@pytest.mark.parametrize("start, moved", [
    (SphereGeometry(0.5, 0.5), SphereGeometry(0.5, 0.5, center=(0.4, 3.9, 1.0))),
    (SlabGeometry(atomistic_width=1.0, buffer_width=0.7), SlabGeometry(atomistic_width=1.0, buffer_width=0.7,
                                                                      center=0.3)),
])
def test_profiles_bin_about_the_regions_current_centre(start, moved):
    model, simulation = model_and_simulation(start)
    reporter = ProfileReporter(model, report_interval=1)
    model.set_region(simulation, moved)
    points = random_points()
    bins = reporter.geometry.profile_bins(reporter.in_region_frame(points), BOX.lengths, reporter.n_bins)
    # The coordinate about the moved region, binned on the reporter's fixed edges. Shifting by the
    # centre's offset and subtracting the new centre round differently in the last bit only, which
    # moves a point across an edge with probability ~1e-15 each: the bins must be equal.
    if isinstance(moved, SphereGeometry):
        expected = moved.profile_bins(points, BOX.lengths, reporter.n_bins)
    else:  # a slab: x relative to its centre, put back about the first centre
        x = np.mod(points[:, 0] - (moved.center - reporter.geometry.center), 4.2)
        expected = np.minimum((x / 4.2 * reporter.n_bins).astype(int), reporter.n_bins - 1)
    np.testing.assert_array_equal(bins, expected)
    assert not np.array_equal(bins, reporter.geometry.profile_bins(points, BOX.lengths, reporter.n_bins))


def test_the_mean_weight_profile_follows_a_moved_sphere():
    model, simulation = model_and_simulation(SphereGeometry(0.5, 0.5))
    reporter = ProfileReporter(model, report_interval=5, n_bins=200)  # shells fine enough to have some inside R
    simulation.reporters.append(reporter)
    model.set_region(simulation, SphereGeometry(0.5, 0.5, center=(0.5, 0.5, 0.5)))
    simulation.step(20)
    mean_weight = reporter.profiles()["mean_weight"]
    edges = reporter.edges
    # In the region's frame every particle with r < R has w = 1 and beyond R + b w = 0, exactly;
    # binned about the old centre both would be mixtures (w ~ 0.1 to 0.9). The mean of ones is
    # one to the rounding of the sums (1e-12).
    inside, outside = edges[1:] <= 0.5, edges[:-1] >= 1.0
    filled = np.isfinite(mean_weight)
    assert np.any(inside & filled) and np.any(outside & filled)
    np.testing.assert_allclose(mean_weight[inside & filled], 1.0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(mean_weight[outside & filled], 0.0)


@pytest.mark.parametrize("backend", ["reference", "native"])
def test_a_checkpoint_restores_the_region_it_was_written_with(tmp_path, backend):
    if backend == "native":
        pytest.importorskip("openmm_mpc.backends.native._openmm_mpc_native")
    start = SphereGeometry(0.5, 0.5)
    model, simulation = model_and_simulation(start, backend)
    simulation.step(5)
    grown = SphereGeometry(0.8, 0.6, center=(1.9, 2.2, 2.0))
    model.set_region(simulation, grown)
    simulation.step(5)
    save_checkpoint(str(tmp_path), model, simulation)
    expected = simulation.context.getState(getForces=True).getForces(asNumpy=True)

    fresh, resumed = model_and_simulation(start, backend)  # built from the scene the run started with
    load_checkpoint(str(tmp_path), fresh, resumed)
    assert fresh.scene.geometry == grown
    forces = resumed.context.getState(getForces=True).getForces(asNumpy=True)
    # Same positions, same region: the same forces to the bit (a stale region would change every
    # force in the old and new shells by O(100) kJ/(mol nm)).
    np.testing.assert_array_equal(forces, expected)


# --- RegionPath (issue 15, item 2): the centre on a user's function of time -----------------------

def circle(time):
    phase = time / (2.0 * unit.picosecond)  # a Quantity divided by one: a bare number
    return (2.1 + 0.8 * np.cos(phase)) * unit.nanometer, (2.1 + 0.8 * np.sin(phase)) * unit.nanometer, 4.0


@pytest.mark.parametrize("interval", [1, 5])
def test_the_path_puts_the_centre_where_the_function_says_at_each_update(interval):
    from openmm_mpc.run.region_path import RegionPath

    model, simulation = model_and_simulation(SphereGeometry(0.5, 0.5))
    path = RegionPath(model, circle, interval=interval)
    path.attach(simulation)
    simulation.step(12)
    last_update = 12 // interval * interval
    time = last_update * 0.01
    expected = (2.1 + 0.8 * np.cos(time / 2.0), 2.1 + 0.8 * np.sin(time / 2.0), 4.0)
    # The same arithmetic on the same numbers (the Quantity only carries the unit): equal to rounding.
    np.testing.assert_allclose(model.scene.geometry.center, expected, rtol=0, atol=1e-12)
    assert path.center(0.3 * unit.picosecond)[2] == 4.0
    # And the forces use it: w of the driver is w of the moved sphere at the current positions.
    points = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    np.testing.assert_array_equal(model.driver.weights, model.scene.geometry.switching_weight(points, BOX.lengths))


def test_a_slabs_path_moves_its_x_and_wraps_into_the_box():
    from openmm_mpc.run.region_path import RegionPath

    model, simulation = model_and_simulation(SlabGeometry(atomistic_width=1.0, buffer_width=0.7))
    RegionPath(model, lambda time: 2.1 * unit.nanometer + time * (300.0 * unit.nanometer / unit.picosecond),
               interval=2).attach(simulation)
    simulation.step(2)
    assert model.scene.geometry.center == pytest.approx((2.1 + 0.02 * 300.0) % 4.2, abs=1e-12)


@pytest.mark.parametrize("center_at, interval, error, match", [
    (None, 1, TypeError, "center_at"),
    (lambda time: (1.0, 2.0), 1, ValueError, "center_at"),
    (circle, 0, ValueError, "interval"),
])
def test_the_path_refuses_what_it_cannot_follow(center_at, interval, error, match):
    from openmm_mpc.run.region_path import RegionPath

    model, simulation = model_and_simulation(SphereGeometry(0.5, 0.5))
    with pytest.raises(error, match=match):
        RegionPath(model, center_at, interval=interval).attach(simulation)
        simulation.step(1)
