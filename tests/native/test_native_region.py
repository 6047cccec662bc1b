"""A region resized during a run on the native backend: the forces hold and use the new geometry,
and a sphere grown to twice its radius over 50 ps keeps the temperature (issue 15, item 3)."""

import numpy as np
import pytest
from openmm import unit

from openmm_mpc import PeriodicBox, Scene, SlabGeometry, SphereGeometry, build_model
from openmm_mpc._units import kinetic_temperature
from openmm_mpc.run.region import RegionSchedule, RegionTableWarning

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from conftest import default_fluid_in_box  # noqa: E402

BOX = PeriodicBox(5.6, 5.6, 5.6)  # 8³ cells of 0.7 nm (conftest.default_fluid_in_box), 3,530 particles of the default fluid


def sphere_scene(geometry=SphereGeometry(0.7, 0.7), seed=3):
    """The default fluid, collision and MBS thermostat with an atomistic sphere, native on CPU."""
    return default_fluid_in_box(BOX, geometry=geometry, backend="native", platform="CPU", seed=seed)


def forces(simulation):
    return simulation.context.getState(getForces=True).getForces(asNumpy=True).value_in_unit(
        unit.kilojoule_per_mole / unit.nanometer)


def region_of(force):
    force = native.as_native(force)
    return tuple(force.getSphereCenter()), force.getAtomisticRadius(), force.getBufferWidth()


@pytest.mark.parametrize("new, table_kept", [(SphereGeometry(1.1, 0.5), False),
                                             (SphereGeometry(0.7, 0.7, center=(2.0, 3.0, 2.5)), True)])
def test_set_region_gives_every_force_the_new_geometry_in_the_context(new, table_kept):
    model = build_model(sphere_scene())
    simulation = model.create_simulation()
    model.buffer_force.set_table([0.0, 2.8], [40.0, 40.0], simulation.context)  # 40 kJ/(mol nm) outwards
    simulation.step(20)
    if table_kept:  # the same shell moved: F(r) from the centre still fits
        model.set_region(simulation, new)
    else:
        with pytest.warns(RegionTableWarning, match="buffer_force_table"):
            model.set_region(simulation, new)
    placed = model.scene.geometry
    assert placed == new.placed(BOX.lengths)
    for force in (model.lj_force, model.collision_force, model.buffer_force.force):
        assert region_of(force) == (placed.center, placed.atomistic_radius, placed.buffer_width)
    assert np.any(model.buffer_force.table != 0.0) == table_kept
    # In the Context: the forces are those of a model built with the new region at the same positions
    # (same kernels and inputs; only the neighbour list's summation order may differ, ~1e-13 relative).
    fresh = build_model(sphere_scene(new))
    fresh_simulation = fresh.create_simulation()
    if table_kept:
        fresh.buffer_force.set_table([0.0, 2.8], [40.0, 40.0], fresh_simulation.context)
    fresh_simulation.context.setPositions(simulation.context.getState(getPositions=True).getPositions())
    running = forces(simulation)
    np.testing.assert_allclose(running, forces(fresh_simulation), rtol=0, atol=1e-9 * np.abs(running).max())


def test_set_region_refuses_a_sphere_too_large_for_the_box_naming_the_parameter():
    model = build_model(sphere_scene())
    simulation = model.create_simulation()
    with pytest.raises(ValueError, match="^atomistic_radius: .*half the smallest box edge"):
        model.set_region(simulation, SphereGeometry(2.2, 0.7))  # 2.9 nm > 2.8 nm
    assert model.scene.geometry.atomistic_radius == 0.7  # nothing changed
    assert region_of(model.lj_force)[1] == 0.7


def growth_report_temperatures(duration, seed, report=5.0):
    """Mean T (K) over each ``report`` ps while the sphere grows from R = 0.7 to 1.4 nm over ``duration`` ps,
    from T sampled every 0.1 ps, after 5 ps at R = 0.7 nm; and the model."""
    model = build_model(sphere_scene(seed=seed))
    simulation = model.create_simulation()
    simulation.step(500)
    RegionSchedule(model, SphereGeometry(1.4, 0.7), duration).attach(simulation)
    samples = []
    for _ in range(int(round(duration / 0.1))):
        simulation.step(10)
        velocities = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True)
        velocities = velocities.value_in_unit(unit.nanometer / unit.picosecond)
        samples.append(kinetic_temperature(velocities - velocities.mean(0), model.masses))
    return np.reshape(samples, (-1, int(round(report / 0.1)))).mean(1), model


def test_a_sphere_grown_to_twice_its_radius_over_50_ps_keeps_t_within_2_percent_at_every_report():
    # Measured (validation/region_growth.py, docs/validation.md §8, seeds 1-3): the mean T over a
    # 5 ps report fluctuates by 0.3-0.5% with or without the growth, and the growth runs stay within
    # 0.93% of the set T (150 K then; seed 1: 0.80%); 2% is at least 4 standard deviations of a report (10 reports
    # fail by chance with p < 1e-3), while a growth 100 times faster (0.5 ps) heats a report by 8%.
    temperatures, model = growth_report_temperatures(50.0, seed=1)
    assert temperatures.size == 10
    assert np.all(np.abs(temperatures / model.scene.state.temperature - 1.0) < 0.02), temperatures
    assert model.scene.geometry.atomistic_radius == 1.4  # the schedule reached its target ...
    assert region_of(model.lj_force)[1] == 1.4  # ... in the forces too


def test_a_slab_widened_during_a_run_is_in_every_force_and_acts_as_a_new_model():
    scene = Scene.default().replace(backend="native", platform="CPU", seed=2)
    model = build_model(scene)
    simulation = model.create_simulation()
    simulation.step(20)
    wider = SlabGeometry(3.5, 1.4, center=6.0)
    model.set_region(simulation, wider)
    for force in (model.lj_force, model.collision_force, model.buffer_force.force):
        force = native.as_native(force)
        assert (force.getSlabCenter(), force.getAtomisticWidth(), force.getBufferWidth()) == (6.0, 3.5, 1.4)
    fresh = build_model(scene.replace(geometry=wider))
    fresh_simulation = fresh.create_simulation()
    fresh_simulation.context.setPositions(simulation.context.getState(getPositions=True).getPositions())
    running = forces(simulation)  # same kernels and inputs: equal but for the summation order
    np.testing.assert_allclose(running, forces(fresh_simulation), rtol=0, atol=1e-9 * np.abs(running).max())


def test_the_shipped_slab_table_is_dropped_for_a_wider_slab_and_kept_for_the_same_one():
    scene = Scene.default_with_buffer_force().replace(backend="native", platform="CPU")
    model = build_model(scene)
    simulation = model.create_simulation()
    model.set_region(simulation, scene.geometry)  # the same slab: F_x(x) still fits
    assert model.scene.buffer_force_table == scene.buffer_force_table
    assert np.any(model.buffer_force.table != 0.0)
    with pytest.warns(RegionTableWarning, match="dropped to zero"):
        model.set_region(simulation, SlabGeometry(2.8, 1.4))
    assert model.scene.buffer_force_table is None
    assert np.all(model.buffer_force.table == 0.0)
