"""The command line alone: arguments reach the run workflow as meant, and bad input is one line.

The workflow functions are replaced by recorders here, so nothing runs; the workflow itself is
tested in test_run_workflow.py, and a few whole commands end to end in the other test files.
"""

import pytest

from openmm_mpc import Scene, cli
from openmm_mpc.run.guard import InstabilityError
from openmm_mpc.scene.scene import DEFAULT_BUFFER_FORCE_TABLE
from conftest import error_lines, make_scene


def test_run_defaults_to_the_default_scene_with_its_shipped_table(recorded):
    assert cli.main(["run", "--steps", "20", "--report-interval", "10", "--backend", "reference"]) == 0
    (scene, out, options), = recorded
    assert scene.buffer_force_table == DEFAULT_BUFFER_FORCE_TABLE and out == "runs/default"
    assert scene.replace(buffer_force_table=None) == Scene.default().replace(steps=20, report_interval=10,
                                                                              backend="reference")
    assert options == {"checkpoint_every": None, "resume": False, "overwrite": False} and scene.execution.threads is None
    assert cli.main(["run", "--no-buffer-force", "--seed", "5", "--checkpoint-every", "40", "--threads", "2"]) == 0
    scene, _, options = recorded[1]
    assert scene.buffer_force_table is None and scene.run.seed == 5 and scene.execution.threads == 2
    assert options == {"checkpoint_every": 40, "resume": False, "overwrite": False}


def test_resume_takes_the_runs_own_scene_with_the_new_total(recorded, tmp_path):
    make_scene(steps=30).to_toml(tmp_path / "scene.toml")
    assert cli.main(["run", "--resume", str(tmp_path), "--steps", "60"]) == 0
    (scene, out, options), = recorded
    assert scene.run.steps == 60 and scene.n_particles == make_scene().n_particles
    assert out == str(tmp_path) and options["resume"] is True


@pytest.mark.parametrize("argv, flag", [(["run", "--steps", "many"], "--steps"),
                                        (["run", "--backend", "gpu"], "--backend"),
                                        (["match", "--tolerance", "tight"], "--tolerance"),
                                        (["transport", "--fluid", "water"], "--fluid")])
def test_a_malformed_flag_exits_with_code_2_naming_it(argv, flag, capsys):
    with pytest.raises(SystemExit) as stopped:
        cli.main(argv)
    assert stopped.value.code == 2
    last = error_lines(capsys)[-1]
    assert last.startswith("python -m openmm_mpc") and f"argument {flag}" in last


@pytest.mark.parametrize("argv, name", [(["run", "--checkpoint-every", "-5"], "checkpoint_every"),
                                        (["run", "--resume", "nowhere", "--config", "a.toml"], "resume"),
                                        (["run", "--resume", "nowhere"], "resume")])
def test_bad_run_values_give_one_line_naming_the_parameter(argv, name, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # --checkpoint-every is refused before anything is written
    assert cli.main(argv) == 2
    lines = error_lines(capsys)
    assert len(lines) == 1 and lines[0].startswith(f"openmm-mpc: error: {name}:")
    assert not (tmp_path / "runs").exists()


def test_a_bad_scene_value_names_it(tmp_path, capsys):
    config = tmp_path / "bad.toml"
    config.write_text(make_scene().to_toml().replace("time_step_ps = 0.01", "time_step_ps = -0.01"))
    assert cli.main(["run", "--config", str(config), "--out", str(tmp_path / "x")]) == 2
    lines = error_lines(capsys)
    assert len(lines) == 1 and "time_step" in lines[0]


def test_a_blow_up_exits_with_code_3(monkeypatch, capsys):
    def blow_up(scene, out, **options):
        raise InstabilityError("unstable at step 7: particle 3")
    monkeypatch.setattr(cli, "run_scene", blow_up)
    assert cli.main(["run"]) == 3
    assert error_lines(capsys) == ["openmm-mpc: run stopped: unstable at step 7: particle 3"]
