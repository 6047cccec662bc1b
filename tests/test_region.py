"""A region resized during a run (issue 15, item 3), reference backend and the parts shared by both:
validation of the new geometry, the driver's refresh of w, the buffer force, the schedule."""

import numpy as np
import pytest
from openmm import unit

from openmm_mpc import PeriodicBox, Scene, SlabGeometry, SphereGeometry, build_model
from conftest import default_fluid_in_box, make_scene
from openmm_mpc.run.region import RegionFollower, RegionSchedule, RegionTableWarning, interpolate_geometry

BOX = PeriodicBox(4.2, 4.2, 4.2)  # 6³ cells of 0.7 nm (conftest.default_fluid_in_box), 1,489 particles of the default fluid


def reference(geometry=SphereGeometry(0.5, 0.5)):
    model = build_model(default_fluid_in_box(BOX, geometry=geometry, backend="reference", platform="CPU",
                                                seed=4))
    return model, model.create_simulation()


def positions(simulation):
    return simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)


def test_after_set_region_the_driver_and_the_lj_force_hold_w_of_the_new_geometry():
    model, simulation = reference()
    simulation.step(10)
    new = SphereGeometry(0.9, 0.6, center=(1.0, 2.0, 3.0))
    model.set_region(simulation, new)
    expected = new.switching_weight(positions(simulation), BOX.lengths)
    assert np.any(expected != SphereGeometry(0.5, 0.5).placed(BOX.lengths).switching_weight(
        positions(simulation), BOX.lengths))  # the test can tell the two regions apart
    # The same function of the same positions: equal to the bit, in the driver and in the force.
    np.testing.assert_array_equal(model.driver.weights, expected)
    np.testing.assert_array_equal([model.lj_force.getParticleParameters(i)[0] for i in range(expected.size)], expected)
    assert model.driver.scene.geometry == model.scene.geometry == new
    context = simulation.context
    assert [context.getParameter(name) for name in ("inner_radius", "outer_radius", "center_x", "center_y",
                                                    "center_z")] == [0.9, 1.5, 1.0, 2.0, 3.0]
    simulation.step(10)  # the driver's own refresh (every step) and collision use it from then on
    np.testing.assert_array_equal(model.driver.weights, new.switching_weight(positions(simulation), BOX.lengths))


def test_the_reference_buffer_force_acts_in_the_new_shell_only():
    model = build_model(default_fluid_in_box(BOX, geometry=SphereGeometry(0.5, 0.5), backend="reference"))
    model.buffer_force.force.setForceGroup(1)  # to read the buffer force alone
    simulation = model.create_simulation()
    model.buffer_force.set_table([0.0, 2.1], [40.0, 40.0], simulation.context)
    model.set_region(simulation, SphereGeometry(0.5, 0.5, center=(1.0, 1.0, 1.0)))  # the same shell moved: kept
    assert np.all(model.buffer_force.table == 40.0)
    points = positions(simulation)
    points[0] = (1.0 + 0.75, 1.0, 1.0)  # mid-shell of the moved sphere, on +x
    points[1] = (2.1 + 0.75, 2.1, 2.1)  # mid-shell of the old one: r = 2.4 nm from the new centre
    simulation.context.setPositions(points * unit.nanometer)
    force = simulation.context.getState(getForces=True, groups={1}).getForces(asNumpy=True)
    force = force.value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
    # A constant table: 40 kJ/(mol nm) along r-hat = +x, exact but for the rounding of the lookup (~1e-12).
    np.testing.assert_allclose(force[0], [40.0, 0.0, 0.0], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(force[1], [0.0, 0.0, 0.0])


def test_a_table_for_another_shell_is_dropped_with_a_warning():
    model, simulation = reference()
    model.buffer_force.set_table([0.0, 2.1], [40.0, 40.0], simulation.context)
    with pytest.warns(RegionTableWarning, match="dropped to zero"):
        model.set_region(simulation, SphereGeometry(0.8, 0.5))
    assert np.all(model.buffer_force.table == 0.0)


@pytest.mark.parametrize("geometry, error, match", [
    (SphereGeometry(1.7, 0.5), ValueError, "^atomistic_radius: "),  # R + b = 2.2 nm > 2.1 nm
    (SlabGeometry(0.7, 0.5), TypeError, "^geometry: a running model keeps its kind"),
    (SphereGeometry(0.0, 0.0), ValueError, "^geometry: has_lj would change"),
])
def test_set_region_refuses_what_the_running_model_cannot_take(geometry, error, match):
    model, simulation = reference()
    with pytest.raises(error, match=match):
        model.set_region(simulation, geometry)
    assert model.scene.geometry == SphereGeometry(0.5, 0.5).placed(BOX.lengths)


def test_a_slab_too_wide_for_the_box_is_refused_naming_the_geometry():
    model, simulation = reference(SlabGeometry(1.4, 0.7))
    with pytest.raises(ValueError, match="^geometry: atomistic_width \\+ 2 buffer_width"):
        model.set_region(simulation, SlabGeometry(3.0, 0.7))


def test_interpolate_geometry_is_linear_in_every_length():
    start, target = SphereGeometry(0.7, 0.7, (1.0, 1.0, 1.0)), SphereGeometry(1.4, 0.5, (2.0, 1.0, 0.0))
    half = interpolate_geometry(start, target, 0.5)
    # one multiply-add per length: within a few ulps of the exact mid-point
    assert (half.atomistic_radius, half.buffer_width, *half.center) == pytest.approx((1.05, 0.6, 1.5, 1.0, 0.5),
                                                                                     abs=1e-15)
    assert interpolate_geometry(start, target, 1.0) == target


def test_the_schedule_grows_the_region_linearly_and_stops_at_the_target():
    model, simulation = reference()
    schedule = RegionSchedule(model, SphereGeometry(0.9, 0.5), duration=0.4, interval=10)  # 40 steps
    schedule.attach(simulation)
    simulation.step(20)
    # after 20 of 40 steps, R is half-way (0.5 + 0.5 · 0.4 nm), up to the rounding of 20·0.01/0.4
    assert model.scene.geometry.atomistic_radius == pytest.approx(0.7, abs=1e-12)
    simulation.step(30)
    assert model.scene.geometry == SphereGeometry(0.9, 0.5).placed(BOX.lengths)
    np.testing.assert_array_equal(model.driver.weights,
                                  model.scene.geometry.switching_weight(positions(simulation), BOX.lengths))


@pytest.mark.parametrize("keyword, value, match", [("duration", 0.0, "^duration: "), ("interval", 0, "^interval: ")])
def test_the_schedule_refuses_a_bad_duration_or_interval(keyword, value, match):
    model, _ = reference()
    arguments = {"duration": 1.0, "interval": 10, keyword: value}
    with pytest.raises(ValueError, match=match):
        RegionSchedule(model, SphereGeometry(0.9, 0.5), **arguments)


# --- RegionFollower (issue 15, item 2): the region's centre on a group's centre of mass ---------

def follower_run(geometry, atoms_of, interval=1, velocity=None):
    """A reference model of the small scene with ``geometry`` and a follower of the atoms ``atoms_of(positions)``
    picks; ``velocity`` (nm/ps, 3) is added to the group's velocities before the run."""
    model = build_model(make_scene(geometry=geometry, platform="Reference"))
    simulation = model.create_simulation()
    atoms = atoms_of(positions(simulation))
    if velocity is not None:
        v = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(VELOCITY)
        v[atoms] += velocity
        simulation.context.setVelocities(v * VELOCITY)
    RegionFollower(model, atoms, interval=interval).attach(simulation)
    return model, simulation, atoms


VELOCITY = unit.nanometer / unit.picosecond


def straddling(points):
    """Three particles nearest x = 0 and three nearest x = L_x: a group across the periodic boundary in x."""
    order = np.argsort(points[:, 0])
    return np.concatenate([order[:3], order[-3:]])


def min_image_com(points, masses, box):
    """The group's centre of mass unwrapped around its first member, folded into the box (the test's own)."""
    box = np.asarray(box)
    unwrapped = points[0] + (points - points[0]) - box * np.round((points - points[0]) / box)
    return np.mod(np.sum(masses[:, None] * unwrapped, axis=0) / masses.sum(), box)


@pytest.mark.parametrize("geometry", [SlabGeometry(0.7, 0.9), SphereGeometry(0.4, 0.5)])
def test_the_follower_puts_the_centre_on_the_groups_minimum_image_centre_of_mass(geometry):
    model, simulation, atoms = follower_run(geometry, straddling)
    simulation.step(1)
    box = model.scene.box.lengths
    points = positions(simulation)[atoms]
    expected = min_image_com(points, model.masses[atoms], box)
    naive = np.mean(points, axis=0)
    # across the boundary: the minimum-image centre is near x = 0 (or L_x), the naive mean near L_x / 2
    assert min(expected[0], box[0] - expected[0]) < 0.5 and abs(naive[0] - 0.5 * box[0]) < 0.5
    center = np.atleast_1d(model.scene.geometry.center)
    # the same sums in another order: a few ulps of a few nm
    np.testing.assert_allclose(center, expected[:center.size], rtol=0, atol=1e-12)
    assert model.driver.scene.geometry == model.scene.geometry
    np.testing.assert_array_equal(model.driver.weights,
                                  model.scene.geometry.switching_weight(positions(simulation), box))


def test_the_region_keeps_up_with_a_drifting_group():
    interval, drift_velocity = 5, np.array([2.0, 1.0, -1.0])  # nm/ps, ≫ the thermal 0.18 nm/ps of argon at 150 K
    sphere = SphereGeometry(0.4, 0.5)

    def group(points):  # the ten particles nearest the sphere's centre, the middle of the box
        box = np.asarray(make_scene().box.lengths)
        d = points - 0.5 * box
        d -= box * np.round(d / box)
        return np.argsort(np.sum(d**2, axis=1))[:10]

    model, simulation, atoms = follower_run(sphere, group, interval=interval, velocity=drift_velocity)
    box = np.asarray(model.scene.box.lengths)
    start = np.asarray(model.scene.geometry.placed(box).center if model.scene.geometry.center is None
                       else model.scene.geometry.center)
    com = lambda: min_image_com(positions(simulation)[atoms], model.masses[atoms], box)
    last = com()
    moved = 0.0
    for step in range(1, 31):
        simulation.step(1)
        now = com()
        lag = now - np.asarray(model.scene.geometry.center)
        lag = np.linalg.norm(lag - box * np.round(lag / box))
        if step % interval == 0:
            assert lag < 1e-12  # just moved onto it
            step_drift = now - last
            moved += np.linalg.norm(step_drift - box * np.round(step_drift / box))
            last = now
        elif step > interval:  # (before the first update the region is where the scene put it)
            # between updates it lags by the group's drift since the last one, at most its drift in `interval` steps
            since = now - last
            assert lag == pytest.approx(np.linalg.norm(since - box * np.round(since / box)), abs=1e-12)
    travelled = np.asarray(model.scene.geometry.center) - start
    travelled = np.linalg.norm(travelled - box * np.round(travelled / box))
    # 0.3 ps at the 2.45 nm/ps common speed would be 0.73 nm; collisions with the neighbours slow the
    # group, so only a clear fraction of that is asked (far above the thermal 0.18 nm/ps · 0.3 ps / √10)
    assert travelled > 0.2 and moved > 0.2


def test_following_a_group_keeps_the_momentum():
    model, simulation, atoms = follower_run(SphereGeometry(0.4, 0.5), straddling)
    scene = model.scene
    momentum = lambda: np.sum(model.masses[:, None] * simulation.context.getState(getVelocities=True)
                              .getVelocities(asNumpy=True).value_in_unit(VELOCITY), axis=0)
    initial = momentum()
    simulation.step(60)
    assert model.scene.geometry.center != SphereGeometry(0.4, 0.5).placed(scene.box.lengths).center  # it moved
    thermal = np.sqrt(model.masses.sum() * scene.lennard_jones.mass * scene.kT)
    # As in test_runs: pair forces (capped core included) are antisymmetric, collisions keep each cell's
    # momentum and the CMMotionRemover takes out what rounding leaves, whatever the region: rounding only.
    assert np.linalg.norm(momentum() - initial) / thermal < 1e-10


@pytest.mark.parametrize("atoms, interval, match", [([], 1, "^atoms: "), ([10**6], 1, "^atoms: "),
                                                    ([0], 0, "^interval: ")])
def test_the_follower_refuses_bad_atoms_or_interval(atoms, interval, match):
    model = build_model(make_scene())
    with pytest.raises(ValueError, match=match):
        RegionFollower(model, atoms, interval=interval)
