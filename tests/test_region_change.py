"""A region change declared in the scene (issue 15): a schedule or a follower from Python and TOML,
run by run_scene, and resumed to the very run that never stopped."""

import numpy as np
import pytest

from conftest import assert_resumed_run_is_the_straight_one, default_fluid_in_box
from openmm_mpc import PeriodicBox, Scene, SphereGeometry
from openmm_mpc.run.workflow import run_scene
from openmm_mpc.scene.region_change import FollowAtoms, GeometrySchedule

BOX = PeriodicBox(4.2, 4.2, 4.2)  # 6³ cells of 0.7 nm (conftest.default_fluid_in_box), 1,489 particles of the default fluid


def sphere_scene(region_change, steps=60):
    return default_fluid_in_box(BOX, geometry=SphereGeometry(0.5, 0.5), region_change=region_change,
                                   backend="reference", platform="Reference", seed=5, steps=steps, report_interval=10)


@pytest.mark.parametrize("change", [
    GeometrySchedule(SphereGeometry(0.9, 0.6), duration=0.4, start=0.1, interval=5),
    FollowAtoms(atoms=range(20), interval=3),
])
def test_a_region_change_goes_through_toml_unchanged(tmp_path, change):
    scene = sphere_scene(change)
    path = tmp_path / "scene.toml"
    scene.to_toml(path)
    assert Scene.from_toml(path) == scene
    assert Scene.from_toml(path).region_change == change


@pytest.mark.parametrize("change, message", [
    (GeometrySchedule(SphereGeometry(1.8, 0.5), duration=1.0), "region_change.target: atomistic_radius"),
    (FollowAtoms(atoms=[2000]), "region_change.atoms: indices must be below the scene's 1489 particles"),
])
def test_a_change_the_running_model_cannot_take_is_refused_naming_it(change, message):
    with pytest.raises(ValueError, match=message):
        sphere_scene(change)


def test_a_region_change_of_another_kind_or_an_unknown_kind_is_refused():
    from openmm_mpc import SlabGeometry

    with pytest.raises(TypeError, match="region_change.target: a running model keeps its kind"):
        sphere_scene(GeometrySchedule(SlabGeometry(1.0, 0.7), duration=1.0))
    data = sphere_scene(None).to_dict()
    data["region_change"] = {"kind": "spiral", "interval": 3}
    with pytest.raises(ValueError, match="region_change.kind: unknown region_change kind 'spiral'"):
        Scene.from_dict(data)


def test_run_scene_grows_the_region_on_the_schedule(tmp_path):
    # 60 steps of 0.01 ps: the schedule starts at 0.1 ps (step 10) and ends at 0.5 ps (step 50).
    scene = sphere_scene(GeometrySchedule(SphereGeometry(0.9, 0.6), duration=0.4, start=0.1, interval=5))
    run_scene(scene, str(tmp_path / "run"))
    with np.load(tmp_path / "run" / "checkpoint.npz") as arrays:
        import json
        assert json.loads(str(arrays["geometry"]))["atomistic_radius_nm"] == 0.9


@pytest.mark.parametrize("change", [
    GeometrySchedule(SphereGeometry(0.9, 0.6), duration=0.4, start=0.1, interval=5),
    FollowAtoms(atoms=range(20), interval=7),
])
def test_a_run_with_a_region_change_resumed_midway_is_the_run_that_never_stopped(tmp_path, change):
    """Reference platform, checkpoint at step 30 (mid-change; 30 is not a multiple of the follower's
    interval 7, so the resumed follower must keep the steps of the first run): the frames, final
    positions and velocities equal to the bit."""
    assert_resumed_run_is_the_straight_one(sphere_scene(change), tmp_path, split_step=30, frames=6)
