"""The buffer force's motion correction (``FollowAtoms(motion_correction_time)``, ``BufferForce.setMotionCorrection``).

U = τ v·F on the layer's particles, v the region's velocity from its last move; the plugin's own
tests check the force against the energy's gradient and the device against the host
(plugin/tests/TestBufferMotionCorrection.cpp, opencl/TestOpenCLBufferForce.cpp). Here: the scene
option reaches the force, the reference backend refuses it in one line, and each move of the region
gives the force the centre's minimum-image displacement over the time since the previous move, and the
``"switching"`` shape's field (tests/test_motion_correction_shape.py) follows the table and the region.
"""

import numpy as np
import pytest

import openmm_mpc
from conftest import assert_resumed_run_is_the_straight_one
from openmm_mpc import FollowAtoms, SphereGeometry
from openmm_mpc.buffer.motion_correction import switching_shaped_field
from openmm_mpc.run.region import RegionTableWarning, set_region

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)


def scene(tau):
    return openmm_mpc.Scene.formula_matched().replace(
        box=openmm_mpc.PeriodicBox(4.9, 4.9, 4.9), geometry=SphereGeometry(1.0, 0.7, (4.8, 2.45, 2.45)),
        region_change=FollowAtoms(atoms=[0], interval=10, motion_correction_time=tau))


def test_scene_option_reaches_the_native_force_and_the_reference_backend_refuses(tmp_path):
    with_correction = scene(0.4)
    with_correction.to_toml(tmp_path / "scene.toml")
    assert openmm_mpc.Scene.from_toml(tmp_path / "scene.toml").region_change == with_correction.region_change
    assert FollowAtoms(atoms=[0]).motion_correction_time == 0.0  # off unless asked for
    with pytest.raises(ValueError, match="motion_correction_time"):
        FollowAtoms(atoms=[0], motion_correction_time=-0.1)
    model = openmm_mpc.build_model(with_correction.replace(backend="native"))
    assert model.buffer_force.motion_correction_time == 0.4
    with pytest.raises(ValueError, match="region_change.motion_correction_time: needs the native backend"):
        openmm_mpc.build_model(with_correction.replace(backend="reference"))


def test_each_move_sets_the_centres_minimum_image_velocity():
    model = openmm_mpc.build_model(scene(0.4).replace(backend="native", platform="CPU"))
    simulation = model.create_simulation()
    simulation.reporters.clear()  # no follower: the test moves the region itself
    force = model.buffer_force.force
    geometry = model.scene.geometry
    set_region(model, simulation, geometry)  # the first move has no earlier one: v = 0
    assert force.getRegionVelocity() == [0.0, 0.0, 0.0]
    simulation.step(20)
    # across the periodic boundary in x: 4.8 -> 0.1 is +0.2 nm, not -4.7 nm, over 20 steps of 0.01 ps
    set_region(model, simulation, geometry.replace(center=(0.1, 2.45, 2.40)))
    dt = model.scene.run.time_step
    np.testing.assert_allclose(force.getRegionVelocity(), [0.2 / (20 * dt), 0.0, -0.05 / (20 * dt)], rtol=1e-9,
                               atol=1e-12)
    assert force.getMotionCorrectionTime() == 0.4


def test_a_followed_region_with_the_correction_resumed_midway_is_the_run_that_never_stopped(tmp_path):
    """Reference platform (bit-exact), the region following 20 particles every 7 steps with a non-zero
    table, checkpointed at step 30 (between moves, so the force still uses the velocity of the move at
    step 28): the resumed run's frames and final state equal the straight run's to the bit."""
    grid = np.linspace(0.0, 1.2, 121)  # F(r) > 0 across the 0.5–1.0 nm shell, so that U = τ v·F moves particles
    shell = (grid > 0.5) & (grid < 1.0)
    force = np.where(shell, 30.0 * np.sin(np.pi * (grid - 0.5) / 0.5), 0.0)
    table = tmp_path / "table.csv"
    np.savetxt(table, np.column_stack([grid, force]), delimiter=",", header="r_nm,force_kJ_per_mol_nm", comments="")
    scene = openmm_mpc.Scene.default().replace(
        box=openmm_mpc.PeriodicBox(4.2, 4.2, 4.2), collision=openmm_mpc.Scene.default().collision.replace(cell_size=0.7),
        geometry=SphereGeometry(0.5, 0.5), buffer_force_table=str(table), backend="native", platform="Reference",
        region_change=FollowAtoms(atoms=range(20), interval=7, motion_correction_time=0.4), seed=5, steps=60,
        report_interval=10)
    assert_resumed_run_is_the_straight_one(scene, tmp_path, split_step=30, frames=6)


def test_the_switching_shape_reaches_the_force_and_follows_the_table_and_the_region(tmp_path):
    shaped = scene(0.4).replace(region_change=FollowAtoms(atoms=[0], interval=10, motion_correction_time=0.4,
                                                          motion_correction_shape="switching"))
    shaped.to_toml(tmp_path / "scene.toml")
    assert openmm_mpc.Scene.from_toml(tmp_path / "scene.toml").region_change.motion_correction_shape == "switching"
    model = openmm_mpc.build_model(shaped.replace(backend="native", platform="CPU"))
    simulation = model.create_simulation()
    table = model.buffer_force

    def expected():
        return switching_shaped_field(table.table, table.grid, table.geometry, table.box_lengths)

    assert np.array_equal(table.force.getMotionCorrectionTable(), expected())
    shell = (table.grid > 1.0) & (table.grid < 1.7)
    table.set_table(table.grid, np.where(shell, 20.0, 0.0), simulation.context)
    assert np.trapezoid(table.force.getMotionCorrectionTable(), table.grid) > 0  # the new table's step, 20 x 0.7
    assert np.array_equal(table.force.getMotionCorrectionTable(), expected())
    # A move keeps the field (a sphere's is in r): equal to the one derived about the new centre up to
    # the rounding of c + r - c (1e-15 nm) over the slope's 2e-6 nm central difference, 1e-9 of G.
    set_region(model, simulation, model.scene.geometry.replace(center=(4.0, 2.45, 2.45)))
    np.testing.assert_allclose(table.force.getMotionCorrectionTable(), expected(), rtol=1e-8, atol=0.0)
    with pytest.warns(RegionTableWarning):  # resized: the old shell's table is dropped, and the field with it
        set_region(model, simulation, model.scene.geometry.replace(atomistic_radius=0.8))
    assert not np.any(table.force.getMotionCorrectionTable())
    new_shell = (table.grid > 0.8) & (table.grid < 1.5)
    table.set_table(table.grid, np.where(new_shell, 20.0, 0.0), simulation.context)
    field = np.array(table.force.getMotionCorrectionTable())
    assert np.all(field[new_shell] > 0) and not np.any(field[~new_shell])
    assert np.array_equal(field, expected())
    assert scene(0.4).region_change.motion_correction_shape == "table"
    assert len(openmm_mpc.build_model(scene(0.4).replace(backend="native")).buffer_force.force
               .getMotionCorrectionTable()) == 0
