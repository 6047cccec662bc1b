"""Checkpoint and restart: 2N steps straight equal N steps, checkpoint, a new process, N more steps."""

import os
import subprocess
import sys

import mdtraj
import numpy as np
import openmm
import pytest

from openmm_mpc import RandomWalkIdentity
from openmm_mpc.cli import main
from conftest import make_scene


def final_state(directory):
    with open(os.path.join(directory, "final_state.xml")) as stream:
        state = openmm.XmlSerializer.deserialize(stream.read())
    return state.getPositions(asNumpy=True)._value, state.getVelocities(asNumpy=True)._value


@pytest.mark.parametrize("identity", [None, RandomWalkIdentity(0.05, update_interval=3)])
def test_restart_is_bit_identical_on_reference(tmp_path, identity):
    scene = make_scene(platform="Reference", identity=identity, steps=60, report_interval=10)
    config = tmp_path / "scene.toml"
    scene.to_toml(config)
    straight, split = tmp_path / "straight", tmp_path / "split"
    assert main(["run", "--config", str(config), "--out", str(straight)]) == 0
    # The first half stops at step 30 with a checkpoint (the collision at step 30 included).
    assert main(["run", "--config", str(config), "--out", str(split), "--steps", "30", "--checkpoint-every", "30"]) == 0
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    subprocess.run([sys.executable, "-m", "openmm_mpc", "run", "--resume", str(split), "--steps", "60"],
                   check=True, env=environment, capture_output=True)
    positions_a, velocities_a = final_state(straight)
    positions_b, velocities_b = final_state(split)
    assert np.array_equal(positions_a, positions_b)
    assert np.array_equal(velocities_a, velocities_b)
    frames_a = mdtraj.load(str(straight / "trajectory.h5"))
    frames_b = mdtraj.load(str(split / "trajectory.h5"))
    assert frames_b.n_frames == frames_a.n_frames == 6
    assert np.array_equal(frames_a.xyz, frames_b.xyz)
