"""A real run in a subprocess, killed (SIGKILL) or stopped (SIGINT, SIGTERM), then resumed to its end.

Everything runs on the Reference platform, where a resumed run is bit for bit the uninterrupted
one: collisions and identity updates are keyed on the step count, and the checkpoint holds the
exact Context state (positions, velocities, step) and the driver's state. So the final states
and trajectories are compared with ``np.array_equal`` (tolerance zero).
"""

import json
import os
import random
import signal
import subprocess
import sys
import time

import mdtraj
import numpy as np
import openmm
import pytest

from openmm_mpc import Scene
from openmm_mpc.run.checkpoint import checkpoint_header
from openmm_mpc.run.record import CHECKPOINT_FILE, LOG_FILE, SCENE_FILE, SUMMARY_FILE
from openmm_mpc.run.workflow import run_scene
from conftest import make_scene

CHECKPOINT_EVERY = 30
# Runs scene.toml (argv[1]) into argv[2]; a third argument: resume. Exits with RunInterrupted's code.
DRIVER = """
import sys
from openmm_mpc import Scene
from openmm_mpc.run.workflow import RunInterrupted, run_scene
try:
    run_scene(Scene.from_toml(sys.argv[1]), sys.argv[2], checkpoint_every={every}, resume=len(sys.argv) > 3)
except RunInterrupted as stopped:
    sys.exit(stopped.exit_code)
""".format(every=CHECKPOINT_EVERY)
ENVIRONMENT = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path), PYTHONWARNINGS="default")


def start(config, out, resume=False):
    command = [sys.executable, "-c", DRIVER, str(config), str(out)] + (["resume"] if resume else [])
    return subprocess.Popen(command, env=ENVIRONMENT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def final_state(out):
    with open(os.path.join(out, "final_state.xml")) as stream:
        state = openmm.XmlSerializer.deserialize(stream.read())
    return (state.getStepCount(), state.getPositions(asNumpy=True)._value, state.getVelocities(asNumpy=True)._value)


def assert_same_run(out, reference_out, steps):
    """Final state bit for bit, the trajectory frame for frame, the summary's step and collision counts."""
    step, positions, velocities = final_state(out)
    step_ref, positions_ref, velocities_ref = final_state(reference_out)
    assert step == step_ref == steps
    assert np.array_equal(positions, positions_ref) and np.array_equal(velocities, velocities_ref)
    frames, frames_ref = (mdtraj.load(os.path.join(path, "trajectory.h5")) for path in (out, reference_out))
    assert frames.n_frames == frames_ref.n_frames
    assert np.array_equal(frames.xyz, frames_ref.xyz)
    summary, summary_ref = (json.loads(open(os.path.join(path, SUMMARY_FILE)).read()) for path in (out, reference_out))
    assert summary["steps"] == summary_ref["steps"] == steps and summary["interrupted"] is False
    assert summary["collision_count"] == summary_ref["collision_count"] == steps // 30


def logged_progress(out):
    """The furthest step the log records (0 if it has no row yet)."""
    path = os.path.join(out, LOG_FILE)
    if not os.path.exists(path):
        return 0
    with open(path) as stream:
        rows = [line.split(",")[0] for line in stream.read().splitlines()[1:]]
    return max([int(row) for row in rows if row.isdigit()] or [0])


def test_sigkill_at_random_moments_then_resume_gives_the_uninterrupted_run(tmp_path):
    """Five runs of 240 steps, checkpoints every 30, killed at seeded random moments between the
    process start and the end of an uninterrupted run; each resumes to step 240 and equals the
    uninterrupted run bit for bit, and none lost more than one checkpoint interval of steps."""
    steps = 240
    scene = make_scene(platform="Reference", steps=steps, report_interval=10)
    config = tmp_path / "scene.toml"
    scene.to_toml(config)
    started = time.perf_counter()
    straight = start(config, tmp_path / "straight")
    assert straight.wait(timeout=60) == 0, straight.stderr.read()
    duration = time.perf_counter() - started
    moments = sorted(random.Random(13).uniform(0.0, duration) for _ in range(5))
    outs = [tmp_path / f"killed{index}" for index in range(len(moments))]
    processes = []
    begin = time.perf_counter()
    for out in outs:
        processes.append(start(config, out))
    for process, moment in zip(processes, moments):
        time.sleep(max(0.0, begin + moment - time.perf_counter()))
        process.send_signal(signal.SIGKILL)
    for process in processes:
        process.wait(timeout=60)
    resumed = []
    for out in outs:
        if not (out / CHECKPOINT_FILE).exists():  # killed before the step-0 checkpoint: nothing ran
            assert logged_progress(out) == 0
            with pytest.raises(ValueError, match="resume: no checkpoint file"):
                run_scene(scene, str(out), resume=True)
            run_scene(scene, str(out), checkpoint_every=CHECKPOINT_EVERY, overwrite=True)  # start it again
            continue
        # At most one checkpoint interval lost: the run never got further than its checkpoint + 30.
        assert logged_progress(out) <= checkpoint_header(out)["step"] + CHECKPOINT_EVERY
        resumed.append(start(out / SCENE_FILE, out, resume=True))
    for process in resumed:
        assert process.wait(timeout=60) == 0, process.stderr.read()
    for out in outs:
        assert_same_run(out, tmp_path / "straight", steps)


@pytest.mark.parametrize("signum, exit_code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stop_signal_writes_summary_final_state_and_checkpoint_and_the_run_resumes(tmp_path, signum, exit_code):
    """Stopped once the log has its first row: exit 130 / 143, no traceback or unclosed-file
    warning, the summary says interrupted at the step S the final state and the checkpoint hold,
    the resume command is printed; resumed to S + 30 it equals an uninterrupted run to S + 30."""
    scene = make_scene(platform="Reference", steps=3000, report_interval=10)
    config = tmp_path / "scene.toml"
    scene.to_toml(config)
    out = tmp_path / "run"
    process = start(config, out)
    deadline = time.perf_counter() + 30
    while logged_progress(out) == 0 and time.perf_counter() < deadline and process.poll() is None:
        time.sleep(0.02)
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == exit_code, stderr
    assert "Traceback" not in stderr and "UnclosedFileWarning" not in stderr
    summary = json.loads((out / SUMMARY_FILE).read_text())
    reached = summary["steps"]
    assert summary["interrupted"] is True and 0 < reached < 3000
    assert final_state(out)[0] == checkpoint_header(out)["step"] == reached
    assert f"resume with: openmm-mpc run --resume {out} --steps 3000" in stderr
    run_scene(Scene.from_toml(str(out / SCENE_FILE)).replace(steps=reached + 30), str(out), resume=True)
    run_scene(scene.replace(steps=reached + 30), str(tmp_path / "straight"))
    step, positions, velocities = final_state(out)
    step_ref, positions_ref, velocities_ref = final_state(tmp_path / "straight")
    assert step == step_ref == reached + 30
    assert np.array_equal(positions, positions_ref) and np.array_equal(velocities, velocities_ref)
    frames = [mdtraj.load(str(path / "trajectory.h5")) for path in (out, tmp_path / "straight")]
    assert frames[0].n_frames == frames[1].n_frames == (reached + 30) // 10
    assert np.array_equal(frames[0].xyz, frames[1].xyz)
