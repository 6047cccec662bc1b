"""Scene construction: every invalid value is refused with its parameter's name; TOML round trip; units."""

import numpy as np
import pytest
from openmm import unit

from openmm_mpc import (ConstantIdentity, ExecutionSettings, LennardJones, MBSThermostat, PeriodicBox,
                        RandomWalkIdentity, RunSettings, Scene, SlabGeometry, SRDCollision, StatePoint)
from conftest import make_scene


@pytest.mark.parametrize("build, name", [
    (lambda: LennardJones(0.0, 1.0, 40.0), "sigma"),
    (lambda: LennardJones(-0.3, 1.0, 40.0), "sigma"),
    (lambda: LennardJones(0.34, 0.0, 40.0), "epsilon"),
    (lambda: LennardJones(0.34, -5 * unit.kelvin, 40.0), "epsilon"),
    (lambda: LennardJones(0.34, 1.0, 0.0), "mass"),
    (lambda: LennardJones(0.34, 1.0, 40.0, cutoff=-1.0), "cutoff"),
    (lambda: LennardJones(0.34, 1.0, 40.0, cutoff=0.8, cap_distance=0.9), "cap_distance"),
    (lambda: StatePoint(150.0, 0.0), "number_density"),
    (lambda: StatePoint(0.0, 20.0), "temperature"),
    (lambda: StatePoint(-1.0, 20.0), "temperature"),
    (lambda: RunSettings(time_step=0.0), "time_step"),
    (lambda: RunSettings(time_step=-0.01), "time_step"),
    (lambda: SRDCollision(0.0, 30, 2.0), "cell_size"),
    (lambda: SRDCollision(0.7, 0, 2.0), "collision_interval"),
    (lambda: SRDCollision(0.7, 2.5, 2.0), "collision_interval"),
    (lambda: SRDCollision(0.7, 30, 0.0), "rotation_angle"),
    (lambda: SRDCollision(0.7, 30, 190 * unit.degree), "rotation_angle"),
    (lambda: SRDCollision(0.7, 30, 130.0), "rotation_angle"),  # 130 rad: a likely slip for degrees
    (lambda: MBSThermostat(0.0), "^temperature:"),
    (lambda: ConstantIdentity(1.5), "weight"),
    (lambda: ConstantIdentity(-0.1), "weight"),
    (lambda: RandomWalkIdentity(0.0), "step_size"),
    (lambda: RandomWalkIdentity(0.1, update_interval=0), "update_interval"),
    (lambda: SlabGeometry(-1.0, 1.0), "atomistic_width"),
    (lambda: SlabGeometry(1.0, -1.0), "buffer_width"),
    (lambda: PeriodicBox(4.9, 0.0, 2.1), "^y:"),
    (lambda: ExecutionSettings(platform="GPU"), "^platform:"),
    (lambda: ExecutionSettings(backend="fast"), "^backend:"),
    (lambda: ExecutionSettings(threads=0), "^threads:"),
    (lambda: ExecutionSettings(neighbor_list_skin=-0.1), "^neighbor_list_skin:"),
    (lambda: RunSettings(seed=2**64), "^seed:"),
    (lambda: RunSettings(seed=-1), "seed"),
    (lambda: RunSettings(weight_refresh_interval=0), "weight_refresh_interval"),
    (lambda: make_scene(box=(4.9, 1.4, 1.4)), "cutoff"),
    (lambda: make_scene(atomistic_width=3.5, buffer_width=1.0), "geometry"),
    (lambda: make_scene(box=(5.0, 2.1, 2.1)), "cell_size"),
])
def test_bad_input_names_the_parameter(build, name):
    with pytest.raises(ValueError, match=name):
        build()


@pytest.mark.parametrize("build, name", [
    (lambda: LennardJones(0.34 * unit.kelvin, 1.0, 40.0), "sigma"),
    (lambda: StatePoint("hot", 20.0), "temperature"),
    (lambda: SRDCollision(0.7, 30, 2.0, thermostat=150.0), "thermostat"),
])
def test_wrong_types_raise_type_error(build, name):
    with pytest.raises(TypeError, match=name):
        build()


def test_unknown_identity_mode_and_geometry_in_toml(tmp_path):
    data = Scene.default().to_dict()
    data["identity"] = {"mode": "teleport"}
    with pytest.raises(ValueError, match="identity.mode"):
        Scene.from_dict(data)
    data = Scene.default().to_dict()
    data["geometry"]["kind"] = "cylinder"
    with pytest.raises(ValueError, match="geometry.kind"):
        Scene.from_dict(data)
    data = Scene.default().to_dict()
    data["execution"]["platform"] = "TPU"
    with pytest.raises(ValueError, match="platform"):
        Scene.from_dict(data)


def test_units_are_converted():
    lj = LennardJones(3.4 * unit.angstrom, 120 * unit.kelvin, 39.948 * unit.amu, cutoff=8.5 * unit.angstrom)
    assert lj.sigma == pytest.approx(0.34)
    assert lj.epsilon == pytest.approx(0.99774, rel=1e-4)  # ε = k_B · 120 K
    assert lj.cutoff == pytest.approx(0.85)
    run = RunSettings(time_step=10 * unit.femtosecond)
    assert run.time_step == pytest.approx(0.01)
    assert SRDCollision(7 * unit.angstrom, 30, np.pi / 2).rotation_angle == pytest.approx(np.pi / 2)


@pytest.mark.parametrize("identity", [None, ConstantIdentity(0.5), RandomWalkIdentity(0.05, 2, 0.3)])
def test_toml_round_trip(tmp_path, identity):
    scene = make_scene(identity=identity, thermostat=identity is None)
    path = tmp_path / "scene.toml"
    scene.to_toml(path)
    assert Scene.from_toml(path) == scene


def test_default_scene_matches_the_brief():
    scene = Scene.default()
    assert 2000 <= scene.n_particles <= 4000
    sigma = scene.lennard_jones.sigma
    # The LJ state point of the measured targets (docs/validation.md §2d).
    assert scene.state.number_density * sigma**3 == pytest.approx(0.79)
    assert scene.state.temperature == 154.0 == scene.collision.thermostat.temperature
    assert scene.geometry.buffer_width >= scene.lennard_jones.cutoff
    assert scene.geometry.center == pytest.approx(scene.box.lengths[0] / 2)
    # The matched MPC set (§3d): a = 0.632 nm, so M = n a³ = 5.07, and whole cells along every edge.
    assert scene.n_particles / np.prod(scene.cells_per_edge) == pytest.approx(5.07, abs=0.01)
    assert np.allclose(np.array(scene.box.lengths) / scene.collision.cell_size, scene.cells_per_edge, rtol=1e-12)


def test_formula_matched_scene_is_the_earlier_default():
    scene = Scene.formula_matched()
    # ρ* = 0.8 in 11.2 × 3.5 × 3.5 nm: n V = 0.8 / σ³ × 137.2 nm³ = 2,793 particles, 16 × 5 × 5 cells of 0.7 nm.
    assert scene.state.number_density * scene.lennard_jones.sigma**3 == pytest.approx(0.8)
    assert scene.n_particles == 2793 and tuple(scene.cells_per_edge) == (16, 5, 5)
    assert scene.state.temperature == 150.0 == scene.collision.thermostat.temperature
    assert scene.collision.collision_interval == 30
    assert scene.collision.rotation_angle == pytest.approx(np.radians(126.5))
    # The slab re-placed in its own box, not left at the default box's middle.
    assert scene.geometry.center == pytest.approx(5.6)


def test_replace_changes_run_settings_and_revalidates():
    scene = make_scene()
    changed = scene.replace(steps=10, seed=5)
    assert changed.run.steps == 10 and changed.run.seed == 5 and scene.run.steps != 10
    with pytest.raises(ValueError, match="time_step"):
        scene.replace(time_step=-1.0)


def test_atomistic_cell_thermostat_survives_toml(tmp_path):
    from openmm_mpc import MBSThermostat, SRDCollision

    default = Scene.default()
    collision = default.collision
    scene = default.replace(collision=SRDCollision(collision.cell_size, collision.collision_interval, collision.rotation_angle,
                                                   MBSThermostat(154.0, buffer_cells=True, atomistic_cells=True)))
    path = tmp_path / "scene.toml"
    scene.to_toml(str(path))
    assert "[collision.thermostat]" in path.read_text() and "atomistic_cells = true" in path.read_text()
    assert Scene.from_toml(str(path)).collision.thermostat.atomistic_cells
    with pytest.raises(TypeError, match="atomistic_cells"):
        MBSThermostat(150.0, atomistic_cells=1)


def test_the_shipped_table_refuses_a_scene_it_was_not_iterated_for():
    from openmm_mpc import SlabGeometry

    scene = Scene.default_with_buffer_force()
    assert scene.replace(seed=3).buffer_force_table == scene.buffer_force_table  # run settings are free
    with pytest.raises(ValueError, match="buffer_force_table: .*holds the shipped table.*geometry"):
        scene.replace(geometry=SlabGeometry(2.8, 1.4))
    assert scene.replace(geometry=SlabGeometry(2.8, 1.4), buffer_force_table=None).buffer_force_table is None


def test_a_scene_file_of_the_old_format_is_refused_naming_each_renamed_key():
    """tests/data/scene_v0_default.toml is Scene.default().to_toml() of the format before [collision] and
    [execution]: it is refused (not guessed at), and the message names every old name and its new one."""
    import os

    old = os.path.join(os.path.dirname(__file__), "data", "scene_v0_default.toml")
    with pytest.raises(ValueError) as error:
        Scene.from_toml(old)
    message = str(error.value)
    assert message.startswith("scene: ")
    for old_name, new_name in (("mpc:", "[collision]"), ("collision_interval_steps", "collision_interval"),
                               ("thermostat_temperature_K", "temperature_K"), ("run.platform", "execution.platform"),
                               ("run.backend", "execution.backend"),
                               ("run.neighbor_list_skin_nm", "execution.neighbor_list_skin_nm")):
        assert old_name in message and new_name in message
    # Renamed as the message says, the same file gives the default scene.
    assert Scene.from_dict(Scene.default().to_dict()) == Scene.default()


def test_execution_settings_are_a_section_of_their_own_and_replace_routes_by_name():
    scene = Scene.default().replace(steps=100, seed=3, backend="reference", platform="Reference", threads=2)
    assert (scene.run.steps, scene.run.seed) == (100, 3)
    assert (scene.execution.backend, scene.execution.platform, scene.execution.threads) == ("reference", "Reference", 2)
    data = scene.to_dict()
    assert data["execution"] == {"platform": "Reference", "backend": "reference", "threads": 2,
                                 "neighbor_list_skin_nm": 0.05}
    assert "platform" not in data["run"] and "mpc" not in data
    assert Scene.from_dict(data) == scene
    with pytest.raises(TypeError, match="unknown"):
        scene.replace(stepz=3)
