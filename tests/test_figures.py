"""The run's figures (regions shaded, run length and samples stated) and the progress lines."""

import io

import numpy as np
import pytest

from openmm_mpc import Scene
from openmm_mpc.run import figures, progress
from openmm_mpc.run.progress import Progress, duration_text


def test_the_default_scenes_regions_are_the_slab_its_buffers_and_the_mpc_rest():
    """Slab 2.1 nm about the box's middle, x = 5.688 nm (18 cells of 0.632 nm), buffers 1.4 nm: LJ
    [4.638, 6.738], buffers [3.238, 4.638] and [6.738, 8.138]."""
    spans = figures.region_spans(Scene.default())
    assert [kind for _, _, kind in spans] == ["mpc", "buffer", "lj", "buffer", "mpc"]
    edges = [start for start, _, _ in spans[1:]]
    assert np.allclose(edges, [3.238, 4.638, 6.738, 8.138], atol=11.376 / 1200)
    assert spans[0][0] == 0.0 and spans[-1][1] == pytest.approx(11.376)


def test_the_profile_figure_says_the_run_length_and_samples(tmp_path):
    scene = Scene.default().replace(steps=5000, report_interval=100)
    assert figures.run_description(scene, n_samples=40, start_step=1000) == (
        "5000 steps of 0.01 ps (50 ps), 40 samples every 100 steps from step 1000")
    x = np.linspace(0.175, 11.025, 32)
    profiles = {"x_nm": x, "number_density_nm3": np.full(32, 20.35), "number_density_error": np.full(32, 0.1),
                "temperature_K": np.full(32, 150.0), "temperature_error": np.full(32, 1.0),
                "mean_weight": scene.geometry.switching_weight(scene.geometry.points_at(x), scene.box.lengths)}
    path = tmp_path / "profiles.png"
    figures.plot_profiles(str(path), profiles, scene, n_samples=40, start_step=1000)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_sphere_scenes_regions_are_shells_in_r():
    """A sphere of R = 0.7 nm with a 0.9 nm shell in a 4.9 nm cube: LJ [0, 0.7], buffer [0.7, 1.6],
    MPC beyond, up to half the box edge (the range of r the profiles bin)."""
    from openmm_mpc import SphereGeometry
    from conftest import make_scene

    scene = make_scene(box=(4.9, 4.9, 4.9)).replace(geometry=SphereGeometry(0.7, 0.9))
    spans = figures.region_spans(scene)
    assert [kind for _, _, kind in spans] == ["lj", "buffer", "mpc"]
    assert np.allclose([spans[1][0], spans[2][0]], [0.7, 1.6], atol=2.45 / 1200)
    assert spans[-1][1] == pytest.approx(2.45)


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_progress_lines_give_the_time_left(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(progress.sys, "stderr", stream)
    clock = FakeClock()
    counter = Progress(4, "equilibrate: iteration", enabled=True, min_interval=0.0, clock=clock)
    clock.now = 30.0
    counter.advance(note="max 0.1")
    clock.now = 125.0
    counter.advance(3)
    assert stream.getvalue().splitlines() == [
        "openmm-mpc: equilibrate: iteration 1/4 (max 0.1), 30s elapsed, ~1m30s left",
        "openmm-mpc: equilibrate: iteration 4/4, 2m05s elapsed"]
    assert duration_text(2.4999999999999907) == "2s" and duration_text(7322) == "2h02m"


def test_progress_is_quiet_off_a_terminal_and_with_quiet(monkeypatch):
    stream = io.StringIO()  # not a terminal
    monkeypatch.setattr(progress.sys, "stderr", stream)
    Progress(2, "steps").advance(2)
    assert stream.getvalue() == "" and progress.shown_by_default() is False
    stream.isatty = lambda: True
    assert progress.shown_by_default() is True
    progress.set_quiet(True)
    try:
        assert progress.shown_by_default() is False
    finally:
        progress.set_quiet(False)


def test_step_progress_counts_the_steps_of_a_simulation(monkeypatch):
    from conftest import make_scene
    from openmm_mpc import build_model
    from openmm_mpc.run.progress import StepProgress

    stream = io.StringIO()
    monkeypatch.setattr(progress.sys, "stderr", stream)
    simulation = build_model(make_scene()).create_simulation()
    simulation.step(30)
    reporter = StepProgress(40, "script", interval=10, enabled=True)
    reporter.progress.min_interval = 0.0
    simulation.reporters.append(reporter)
    simulation.step(40)
    lines = stream.getvalue().splitlines()
    assert [line.split(",")[0] for line in lines] == [f"openmm-mpc: script: step {k}/40" for k in (10, 20, 30, 40)]
