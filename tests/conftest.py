import os

import pytest
from openmm import unit

from openmm_mpc import (ExecutionSettings, LennardJones, MBSThermostat, PeriodicBox, PositionIdentity, RunSettings,
                        Scene, SlabGeometry, SRDCollision, StatePoint)


def assert_resumed_run_is_the_straight_one(scene, directory, split_step, frames):
    """Run ``scene`` straight through, and again stopped at ``split_step`` with a checkpoint there and
    resumed (both under ``directory``); assert ``frames`` trajectory frames each and the frames and the
    final states equal to the bit (collisions and identity are keyed on the step: tolerance zero)."""
    import mdtraj
    import numpy as np

    from openmm_mpc.run.workflow import run_scene

    run_scene(scene, str(directory / "straight"))
    run_scene(scene.replace(steps=split_step), str(directory / "split"), checkpoint_every=split_step)
    run_scene(scene, str(directory / "split"), resume=True)
    loaded = [mdtraj.load(str(directory / name / "trajectory.h5")) for name in ("straight", "split")]
    assert loaded[0].n_frames == loaded[1].n_frames == frames
    assert np.array_equal(loaded[0].xyz, loaded[1].xyz)
    finals = [open(directory / name / "final_state.xml").read() for name in ("straight", "split")]
    assert finals[0] == finals[1]


def make_scene(box=(4.9, 2.1, 2.1), atomistic_width=0.7, buffer_width=0.9, thermostat=True, identity=None,
               platform="CPU", seed=11, **settings):
    """A small argon-like scene (default: 7 × 3 × 3 cells of 0.7 nm, ~630 particles); ``settings``
    are run or execution settings by name (as in ``Scene.replace``)."""
    lj = LennardJones.argon()
    temperature = 150.0
    scene = Scene(lennard_jones=lj, state=StatePoint(temperature, 0.8 / lj.sigma**3), box=PeriodicBox(*box),
                  geometry=SlabGeometry(atomistic_width, buffer_width),
                  collision=SRDCollision(0.7, 30, 126.5 * unit.degree, MBSThermostat(temperature) if thermostat else None),
                  identity=identity or PositionIdentity(),
                  run=RunSettings(seed=seed), execution=ExecutionSettings(platform=platform, backend="reference"))
    return scene.replace(**settings) if settings else scene


def default_fluid_in_box(box, cell_size=0.7, **changes):
    """``Scene.default()`` in another box, with the MPC cell size set to one that divides it (0.7 nm
    for the region tests' 4.2 and 5.6 nm cubes; the default's own 0.632 nm does not): the default
    fluid and state point for tests of geometry and regions, not of its transport. ``changes`` as
    in ``Scene.replace``."""
    default = Scene.default()
    return default.replace(box=box, collision=default.collision.replace(cell_size=cell_size), **changes)


@pytest.fixture
def small_scene():
    return make_scene()


# OPENMM_MPC_REQUIRE_NATIVE=1 (CI): the plugin must have been built, so a tests/native module that
# skips itself because it does not import is a failure, not a skip.
REQUIRE_NATIVE = os.environ.get("OPENMM_MPC_REQUIRE_NATIVE", "") not in ("", "0")
NATIVE_TESTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "native")


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    report = outcome.get_result()
    if REQUIRE_NATIVE and report.skipped and str(collector.path).startswith(NATIVE_TESTS + os.sep):
        report.outcome = "failed"
        report.longrepr = (f"OPENMM_MPC_REQUIRE_NATIVE is set but {collector.path.name} skipped: "
                           f"{report.longrepr[-1] if isinstance(report.longrepr, tuple) else report.longrepr}")


@pytest.fixture
def recorded(monkeypatch):
    """The CLI's run_scene replaced by a recorder of its arguments: [(scene, out, options), ...]."""
    from openmm_mpc import cli

    calls = []
    monkeypatch.setattr(cli, "run_scene", lambda scene, out, **options: calls.append((scene, out, options)))
    return calls


def error_lines(capsys):
    """The non-blank lines written to standard error so far."""
    return [line for line in capsys.readouterr().err.splitlines() if line.strip()]
