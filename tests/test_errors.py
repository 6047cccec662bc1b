"""Issue 13's error path: every user error is one line naming the parameter, exit 2; a traceback only
with --debug; the native fallback warns; small defects of the written values and messages."""

import os
import shutil
import tomllib
import warnings

import numpy as np
import openmm
import pytest

from openmm_mpc import Scene, SlabGeometry, cli
from openmm_mpc.backends import native
from openmm_mpc.run import preflight
from openmm_mpc.run.record import RunDirectoryError
from openmm_mpc.run.signals import RunInterrupted
from openmm_mpc.scene.scene import DEFAULT_BUFFER_FORCE_TABLE
from conftest import error_lines, make_scene


def test_a_copy_of_the_shipped_table_under_another_name_is_refused_for_another_slab(tmp_path):
    """Defect 3: before, only the file name was checked, and the copy was accepted with a 2.8 nm slab."""
    copy = tmp_path / "my_table.csv"
    shutil.copy(DEFAULT_BUFFER_FORCE_TABLE, copy)
    with pytest.raises(ValueError, match=r"^buffer_force_table: .*my_table.csv holds the shipped table.*geometry"):
        Scene.default().replace(geometry=SlabGeometry(2.8, 1.4), buffer_force_table=str(copy))
    assert Scene.default().replace(buffer_force_table=str(copy)).buffer_force_table == str(copy)
    scaled = tmp_path / "scaled.csv"
    lines = open(DEFAULT_BUFFER_FORCE_TABLE).read().splitlines()
    rows = [(float(x), 0.5 * float(f)) for x, f in (line.split(",") for line in lines[1:])]
    scaled.write_text("\n".join([lines[0]] + [f"{x},{f}" for x, f in rows]) + "\n")
    # another table is the user's responsibility, but F where the other slab's force never acts is refused...
    with pytest.raises(ValueError, match=r"^buffer_force_table: .*scaled.csv has F nonzero at x = .* never acts"):
        Scene.default().replace(geometry=SlabGeometry(2.8, 1.4), buffer_force_table=str(scaled))
    # ...and taken once it is 0 there
    box = Scene.default().box.lengths
    slab = SlabGeometry(2.8, 1.4).placed(box)
    x = np.array([row[0] for row in rows])
    acting = slab.in_buffer(slab.points_at(x), box)
    scaled.write_text("\n".join([lines[0]] + [f"{x},{f if inside else 0.0}" for (x, f), inside in
                                              zip(rows, acting)]) + "\n")
    other = Scene.default().replace(geometry=SlabGeometry(2.8, 1.4), buffer_force_table=str(scaled))
    assert other.geometry.atomistic_width == 2.8


@pytest.mark.parametrize("argv, start", [
    (["run", "--config", "{tmp}/missing.toml"], "config: no such file"),
    (["run", "--config", "{tmp}"], "config: "),
    (["run", "--out", "{tmp}/a_file"], "out: "),
    (["run", "--out", "{tmp}/a_file/below"], "out: "),
    (["run", "--out", "/proc/openmm-mpc-test/out"], "out: cannot write"),  # not even root writes in /proc
    (["run", "--threads", "0"], "threads: "),
    (["run", "--threads", "-2"], "threads: "),
    (["run", "--config", "{tmp}/syntax.toml"], "config: {tmp}/syntax.toml is not valid TOML"),
    (["equilibrate", "--sampling-steps", "0", "--out", "{tmp}/eq"], "sampling_steps: "),
    (["equilibrate", "--iterations", "0", "--out", "{tmp}/eq"], "iterations: "),
    (["equilibrate", "--bin-width", "0", "--out", "{tmp}/eq"], "bin_width: "),
    (["equilibrate", "--taper", "potential", "--edge-taper", "0", "--out", "{tmp}/eq"], "edge_taper: "),
    (["equilibrate", "--long-wavelength-compressibility", "-1", "--out", "{tmp}/eq"], "long_wavelength_compressibility: "),
    (["equilibrate", "--long-wavelength", "0", "--out", "{tmp}/eq"], "long_wavelength: "),
    (["transport", "--frames", "0"], "frames: "),
    (["transport", "--out", "{tmp}"], "out: "),
])
def test_each_user_error_is_one_line_naming_the_parameter_with_exit_2(argv, start, tmp_path, capsys, recorded):
    """Defect 5 and 8: before, tracebacks (FileNotFoundError, IsADirectoryError, min() of an empty sequence,
    an internal max_lag message) or no refusal at all."""
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "syntax.toml").write_text("[box]\nx_nm = 1\ny_nm = = 2\n")
    argv = [item.format(tmp=tmp_path) for item in argv]
    assert cli.main(argv) == 2
    lines = error_lines(capsys)
    assert len(lines) == 1 and lines[0].startswith("openmm-mpc: error: " + start.format(tmp=tmp_path))
    assert not recorded and not (tmp_path / "eq").exists()
    if "syntax" in argv[-1]:
        assert "line 3" in lines[0]


def test_an_unregistered_platform_and_one_without_a_device_are_refused(monkeypatch, capsys, recorded):
    """Defect 5: --platform CUDA where there is none (or its plugin loads but finds no GPU)."""
    def missing(name):
        raise openmm.OpenMMException(f'There is no registered Platform called "{name}"')
    monkeypatch.setattr(openmm.Platform, "getPlatformByName", staticmethod(missing))
    assert cli.main(["run", "--platform", "CUDA"]) == 2
    line, = error_lines(capsys)
    assert line.startswith("openmm-mpc: error: platform: 'CUDA' is not available here; allowed: [")
    monkeypatch.undo()

    def no_device(*arguments):
        raise openmm.OpenMMException("Error initializing CUDA: CUDA_ERROR_NO_DEVICE (100)\nmore")
    monkeypatch.setattr(preflight.openmm, "Context", no_device)
    with pytest.raises(ValueError, match=r"^platform: 'CPU' cannot create a context here \(Error initializing "
                                         r"CUDA: CUDA_ERROR_NO_DEVICE \(100\)\); allowed: \['Reference'"):
        preflight.check_platform("CPU")
    assert not recorded


def test_run_directory_errors_interrupts_and_debug(monkeypatch, capsys, tmp_path):
    def refuse(scene, out, **options):
        raise RunDirectoryError(f"out: {out} holds another run's results; allowed: --overwrite or a new directory")
    monkeypatch.setattr(cli, "run_scene", refuse)
    assert cli.main(["run", "--out", str(tmp_path)]) == 2
    assert error_lines(capsys) == [f"openmm-mpc: error: out: {tmp_path} holds another run's results; allowed: "
                                   "--overwrite or a new directory"]
    assert cli.main(["run", "--out", str(tmp_path), "--debug"]) == 2
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and err.splitlines()[-1].startswith("openmm-mpc: error: out:")

    def interrupted(scene, out, **options):
        raise RunInterrupted(15, f"openmm-mpc run --resume {out} --steps 5000")
    monkeypatch.setattr(cli, "run_scene", interrupted)
    assert cli.main(["run", "--out", str(tmp_path)]) == 143
    assert error_lines(capsys) == [f"openmm-mpc: interrupted by SIGTERM; resume with: openmm-mpc run --resume "
                                   f"{tmp_path} --steps 5000"]


def test_overwrite_and_checkpoint_every_reach_run_scene(recorded, tmp_path):
    """--overwrite is passed on; --checkpoint-every 0 is "only at the end", as documented in its help."""
    assert cli.main(["run", "--out", str(tmp_path), "--overwrite", "--checkpoint-every", "0"]) == 0
    (_, out, options), = recorded
    assert out == str(tmp_path) and options == {"checkpoint_every": 0, "resume": False, "overwrite": True}
    help_text = cli._parser()._subparsers._group_actions[0].choices["run"].format_help()
    assert "0 or absent: only at the end" in " ".join(help_text.split())


def test_version(capsys):
    with pytest.raises(SystemExit) as stopped:
        cli.main(["--version"])
    assert stopped.value.code == 0 and capsys.readouterr().out == "openmm-mpc 0.1.0\n"


@pytest.fixture
def without_plugin(monkeypatch):
    monkeypatch.setattr(native, "_native", None)
    monkeypatch.setattr(native, "_IMPORT_ERROR", ImportError("No module named '_openmm_mpc_native'"))
    monkeypatch.setattr(native, "_fallback_warned", False)


def test_the_fallback_to_the_reference_backend_warns_once_with_cause_and_fix(without_plugin):
    """Defect 7: before, backend "auto" fell back silently (about 10x slower)."""
    from openmm_mpc.backends import select_backend

    # The cause depends on where openmm_mpc was imported from (the source tree, or an install
    # without the plugin); both name the import error and the fix.
    with pytest.warns(native.NativeFallbackWarning, match=r"(source tree|does not import).*No module named.*pip install \."):
        backend = select_backend("auto")
    assert type(backend).__name__ == "ReferenceBackend"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert native.is_available() is False  # once only


def test_the_cli_prints_the_fallback_warning_as_its_first_line(without_plugin, recorded, capsys):
    assert cli.main(["run", "--steps", "10"]) == 0
    first = error_lines(capsys)[0]
    assert first.startswith("openmm-mpc: warning: ") and "No module named" in first
    assert "falls back to the reference backend" in first and "pip install ." in first


def test_written_values_have_no_float_noise_and_read_back_exactly(tmp_path):
    """Defect 8: cutoff_nm = 0.8500000000000001 before; angles in degrees keep an exact round trip."""
    scene = Scene.default()
    text = scene.to_toml()
    assert "cutoff_nm = 0.85\n" in text and "cap_distance_nm = 0.272\n" in text
    from openmm import unit
    from openmm_mpc import SRDCollision
    for degrees in (126.5, 100.0001, 179.999999):
        collision = SRDCollision(0.7, 30, degrees * unit.degree)
        assert collision.to_dict()["rotation_angle_deg"] == degrees
        assert SRDCollision.from_dict(collision.to_dict()) == collision
    path = tmp_path / "scene.toml"
    scene.to_toml(path)
    assert Scene.from_toml(path) == scene


def test_an_angle_out_of_range_in_a_file_is_explained_in_degrees():
    """Defect 8: before, the message advised radians for a key that holds degrees."""
    data = tomllib.loads(make_scene().to_toml())
    data["collision"]["rotation_angle_deg"] = 1000
    with pytest.raises(ValueError) as error:
        Scene.from_dict(data)
    assert str(error.value) == ("collision.rotation_angle_deg: must be in (0°, 180°] (degrees, as this key's name "
                                "says), got 1000")
    assert "radian" not in str(error.value)


def test_the_output_checks_create_nothing(tmp_path):
    target = tmp_path / "new" / "deeper"
    preflight.check_output_directory(str(target))
    assert os.listdir(tmp_path) == []
