"""A run directory is a record: never rewritten silently, never mixing two runs, portable, readable."""

import json
import os
import re
import shutil
import tomllib

import mdtraj
import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import Scene, build_model
from openmm_mpc.backends import native_available
from openmm_mpc.run.checkpoint import checkpoint_header
from openmm_mpc.run.log import COLUMNS
from openmm_mpc.run.record import CHECKPOINT_FILE, RUN_FILES, TABLE_FILE
from openmm_mpc.run.workflow import RunDirectoryError, run_scene
from conftest import make_scene

DOCS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "outputs.md")


def frame_times(out):
    return mdtraj.load(str(out / "trajectory.h5")).time


def test_a_resume_to_fewer_steps_is_refused_and_changes_nothing(tmp_path):
    """Defect 1: a checkpoint at step 60, resumed to 30 steps: refused naming step 60; the
    trajectory keeps its 6 frames and the summary its bytes (before: cut to 3 frames, 30 steps)."""
    scene = make_scene(platform="Reference", steps=60, report_interval=10)
    out = tmp_path / "run"
    run_scene(scene, str(out), checkpoint_every=30)
    summary = (out / "summary.json").read_bytes()
    with pytest.raises(ValueError, match=r"holds step 60.*--steps 60 or more"):
        run_scene(scene.replace(steps=30), str(out), resume=True)
    assert len(frame_times(out)) == 6 and (out / "summary.json").read_bytes() == summary


def test_a_resume_without_checkpoint_every_extends_the_checkpoint(tmp_path):
    """Defect 1: resumed 60 -> 90 without an interval, the checkpoint moves to 90 (the run's
    interval of 30 kept), so a second resume to 120 keeps all 12 frames, 1 ps apart ... 12 ps × 0.1."""
    scene = make_scene(platform="Reference", steps=60, report_interval=10)
    out = tmp_path / "run"
    run_scene(scene, str(out), checkpoint_every=30)
    run_scene(scene.replace(steps=90), str(out), resume=True)
    assert checkpoint_header(str(out)) == {"step": 90, "run_id": checkpoint_header(str(out))["run_id"],
                                           "checkpoint_every": 30}
    run_scene(scene.replace(steps=120), str(out), resume=True)
    np.testing.assert_allclose(frame_times(out), 0.1 * np.arange(1, 13), rtol=1e-7)  # times stored as float32: 6e-8


def test_a_new_run_into_a_run_directory_is_refused_unless_overwrite(tmp_path):
    """Defect 2: a run with seed 2024 then one with seed 99 into the same directory: refused with
    a RunDirectoryError naming the directory and --overwrite; with overwrite the old run's files
    go (a file of the user's stays), and a resume continues the new run only: frame times 0.1 ...
    0.9 ps, strictly after one another (before: 1, 2, 3, then the old run's 61 ... 70)."""
    out = tmp_path / "run"
    run_scene(make_scene(platform="Reference", seed=2024, steps=60, report_interval=10), str(out), checkpoint_every=30)
    (out / "notes.txt").write_text("mine")
    new = make_scene(platform="Reference", seed=99, steps=30, report_interval=10)
    with pytest.raises(RunDirectoryError, match=re.escape(str(out)) + ".*--overwrite") as refused:
        run_scene(new, str(out))
    assert isinstance(refused.value, ValueError) and len(frame_times(out)) == 6
    run_scene(new, str(out), overwrite=True)
    assert (out / "notes.txt").read_text() == "mine" and checkpoint_header(str(out))["step"] == 30
    run_scene(new.replace(steps=90), str(out), resume=True)
    np.testing.assert_allclose(frame_times(out), 0.1 * np.arange(1, 10), rtol=1e-7)  # float32 times


def test_a_checkpoint_of_another_run_is_refused(tmp_path):
    """Defect 2: a checkpoint copied in from a run with another seed: the resume is refused
    (the run ids differ) and the trajectory keeps its 3 frames."""
    first, second = tmp_path / "first", tmp_path / "second"
    run_scene(make_scene(platform="Reference", seed=2024, steps=30, report_interval=10), str(first))
    scene = make_scene(platform="Reference", seed=99, steps=30, report_interval=10)
    run_scene(scene, str(second))
    shutil.copy(first / CHECKPOINT_FILE, second / CHECKPOINT_FILE)
    with pytest.raises(ValueError, match="the checkpoint in .* belongs to another run"):
        run_scene(scene.replace(steps=60), str(second), resume=True)
    assert len(frame_times(second)) == 3


def test_a_negative_checkpoint_interval_is_refused_before_anything_is_written(tmp_path):
    """Defect 8: refused while the output directory does not even exist."""
    with pytest.raises(ValueError, match="checkpoint_every: must be a positive"):
        run_scene(make_scene(steps=10), str(tmp_path / "run"), checkpoint_every=-1)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600)])
def test_every_output_has_the_mode_a_plain_open_gives(tmp_path, umask, mode):
    """Defect 8: 0666 less the umask for every file (before: summary.json and final_state.xml 0600)."""
    previous = os.umask(umask)
    try:
        run_scene(make_scene(platform="Reference", steps=20, report_interval=10), str(tmp_path / "run"))
    finally:
        os.umask(previous)
    modes = {path.name: path.stat().st_mode & 0o777 for path in (tmp_path / "run").iterdir()}
    assert set(modes) == set(RUN_FILES) - {"last_good_state.xml", TABLE_FILE}
    assert set(modes.values()) == {mode}, modes


@pytest.mark.skipif(not native_available(), reason="the native plugin is not built")
def test_the_run_directory_is_portable_and_records_what_ran(tmp_path):
    """Defect 8: the default scene with its shipped table, backend "auto": scene.toml names the
    table copied beside it (the same bytes) and the backend that ran ("native"); the directory,
    moved elsewhere, resumes there; the native run reports its collisions (before: null): the native
    force collides at the start of the step after each multiple of the interval (28 steps), so 2 by
    step 60, 3 by 90."""
    scene = Scene.default_with_buffer_force().replace(steps=60, report_interval=30, backend="auto")
    out = tmp_path / "run"
    summary = run_scene(scene, str(out))
    recorded = tomllib.loads((out / "scene.toml").read_text())
    assert recorded["buffer"]["table"] == TABLE_FILE and recorded["execution"]["backend"] == "native"
    with open(scene.buffer_force_table, "rb") as stream:
        assert (out / TABLE_FILE).read_bytes() == stream.read()
    interval = scene.collision.collision_interval
    assert summary["backend"] == "native" and summary["collision_count"] == (60 - 1) // interval
    moved = tmp_path / "elsewhere"
    shutil.move(str(out), str(moved))
    resumed = run_scene(Scene.from_toml(str(moved / "scene.toml")).replace(steps=90), str(moved), resume=True)
    assert resumed["steps"] == 90 and resumed["collision_count"] == (90 - 1) // interval and len(frame_times(moved)) == 3


def test_the_log_csv_holds_the_progress_lines(tmp_path):
    """60 steps, a row every 60 // 20 = 3 steps: 20 rows; the last row's energies are the final
    state's (written to 10 significant digits: rel 1e-9) and its temperature 2 E_kin / (n_dof R)
    with n_dof = 3N − 3 where the centre-of-mass motion is removed (6 digits: rel 1e-5)."""
    scene = make_scene(platform="Reference", steps=60, report_interval=10)
    summary = run_scene(scene, str(tmp_path / "run"))
    lines = (tmp_path / "run" / "log.csv").read_text().splitlines()
    assert tuple(lines[0].split(",")) == COLUMNS
    rows = [[float(item) for item in line.split(",")] for line in lines[1:]]
    assert [row[0] for row in rows] == list(range(3, 61, 3))
    assert rows[-1][1] == pytest.approx(60 * scene.run.time_step, rel=1e-9)
    assert rows[-1][3] == pytest.approx(summary["potential_energy_kJ_per_mol"], rel=1e-9)
    assert rows[-1][4] == pytest.approx(summary["kinetic_energy_kJ_per_mol"], rel=1e-9)
    system = build_model(scene).create_simulation().system
    removes = any(isinstance(force, openmm.CMMotionRemover) for force in system.getForces())
    dof = 3 * scene.n_particles - 3 * removes
    gas_constant = unit.MOLAR_GAS_CONSTANT_R.value_in_unit(unit.kilojoule_per_mole / unit.kelvin)
    assert rows[-1][2] == pytest.approx(2 * summary["kinetic_energy_kJ_per_mol"] / (dof * gas_constant), rel=1e-5)


def test_every_summary_key_is_documented_with_a_unit_or_as_a_count_or_fraction(tmp_path):
    """docs/outputs.md names every key of summary.json (nested ones too) and every file a run writes."""
    summary = run_scene(make_scene(platform="Reference", steps=60, report_interval=10), str(tmp_path / "run"))
    with open(DOCS) as stream:
        docs = stream.read()
    keys = set(summary) | {f"{key}.{inner}" for key, value in summary.items() if isinstance(value, dict)
                           for inner in value}
    missing = sorted(key for key in keys if f"`{key.split('.')[-1]}`" not in docs)
    assert not missing
    assert all(f"`{name}`" in docs for name in RUN_FILES)
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["run_id"] == summary["run_id"]


def test_overwrite_keeps_the_table_the_new_scene_reads_from_the_old_run(tmp_path):
    """``--config out/scene.toml --out out --overwrite``: the scene names the run's own copy of the
    buffer-force table, so overwriting must not delete it before it is read (before: the copy was
    removed with the old run's files and the run failed on the missing table)."""
    from openmm_mpc.buffer.iteration import read_table, write_table

    out = tmp_path / "run"
    table = tmp_path / "table.csv"
    box = make_scene().box.lengths
    x = np.linspace(0.0, box[0], 41)
    geometry = make_scene().geometry.placed(box)
    acting = geometry.in_buffer(geometry.points_at(x), box)  # F only where the force acts, as the scene asks
    assert acting.sum() >= 10
    write_table(str(table), x, np.where(acting, np.sin(x), 0.0))
    scene = make_scene(platform="Reference", steps=20, report_interval=10).replace(buffer_force_table=str(table))
    run_scene(scene, str(out))
    again = Scene.from_toml(str(out / "scene.toml"))
    assert os.path.samefile(again.buffer_force_table, out / TABLE_FILE)
    run_scene(again, str(out), overwrite=True)
    force_unit = unit.kilojoule_per_mole / unit.nanometer
    np.testing.assert_array_equal(read_table(str(out / TABLE_FILE))[1].value_in_unit(force_unit),
                                  read_table(str(table))[1].value_in_unit(force_unit))  # the same bytes' values


def test_progress_lines_carry_no_float_noise(tmp_path, capsys):
    """Defect 8: progress times printed as 2.4999999999999907 (a sum of 0.01 ps steps): each line's
    time is now step × 0.01 ps written with at most 6 significant digits, and so is its temperature."""
    run_scene(make_scene(platform="Reference", steps=250, report_interval=50), str(tmp_path / "run"))
    rows = [line.split() for line in capsys.readouterr().err.splitlines() if line[:1].isdigit()]
    assert len(rows) >= 10
    for row in rows:
        assert row[1] == f"{int(row[0]) * 0.01:.6g}"
        assert len(row[2].replace(".", "").replace("-", "").lstrip("0")) <= 6


def test_the_record_and_the_run_identity_keep_the_tables_reach_into_the_core(tmp_path):
    """A scene whose buffer force reaches into the core: scene.toml keeps core_reach_nm beside the copied
    table (before: the [buffer] section was rewritten with the table alone, so a resume pushed only in the
    shell), and two scenes that differ only in the reach are two runs."""
    from openmm_mpc import SphereGeometry
    from openmm_mpc.buffer.iteration import write_table
    from openmm_mpc.run.record import run_identity, write_scene_record

    r = np.round(np.arange(0.0, 2.46, 0.01), 2)
    table = tmp_path / "table.csv"
    write_table(table, r * unit.nanometer, np.where((r >= 0.5) & (r <= 1.6), 1.0, 0.0) * unit.kilojoule_per_mole
                / unit.nanometer, "r")
    scene = make_scene(box=(4.9,) * 3).replace(geometry=SphereGeometry(0.7, 0.9), buffer_force_table=str(table),
                                                buffer_core_reach=0.2)
    out = tmp_path / "run"
    out.mkdir()
    write_scene_record(scene, str(out))
    recorded = tomllib.loads((out / "scene.toml").read_text())["buffer"]
    assert recorded == {"table": TABLE_FILE, "core_reach_nm": 0.2}
    assert Scene.from_toml(str(out / "scene.toml")).buffer_core_reach == 0.2
    assert run_identity(scene) != run_identity(scene.replace(buffer_core_reach=0.25))
    assert run_identity(scene) == run_identity(Scene.from_toml(str(out / "scene.toml")))  # the copy, by content
