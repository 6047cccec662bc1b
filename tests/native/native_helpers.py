"""Helpers of the native-backend tests (each test module skips itself without the plugin)."""

import os

import numpy as np
import openmm
import pytest

from openmm_mpc._units import BOLTZMANN

KT = BOLTZMANN * 150.0
ARGON_MASS = 39.948


def fluid(box, n_per_cell=7, cell=0.7, seed=0, mixed_masses=False, drift=(0.3, -0.1, 0.05), spread=1.0):
    """Random positions (spread over ``spread`` box lengths on each side: unwrapped), Maxwell velocities."""
    box = np.asarray(box, dtype=float)
    rng = np.random.default_rng(seed)
    n = int(round(n_per_cell * np.prod(box / cell)))
    positions = rng.uniform(-spread + 1, spread, (n, 3)) * box if spread > 1 else rng.uniform(0, 1, (n, 3)) * box
    masses = rng.uniform(20, 60, n) if mixed_masses else np.full(n, ARGON_MASS)
    velocities = rng.normal(size=(n, 3)) * np.sqrt(KT / masses)[:, None] + np.asarray(drift)
    return positions, velocities, masses


def make_system(masses, box, forces=()):
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(openmm.Vec3(box[0], 0, 0), openmm.Vec3(0, box[1], 0), openmm.Vec3(0, 0, box[2]))
    for m in masses:
        system.addParticle(float(m))
    for force in forces:
        system.addForce(force)
    return system


def make_context(system, positions, velocities=None, platform="Reference", threads=None, dt=0.002):
    integrator = openmm.VerletIntegrator(dt)
    properties = {"Threads": str(threads)} if (platform == "CPU" and threads) else {}
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName(platform), properties)
    context.setPositions(positions)
    if velocities is not None:
        context.setVelocities(velocities)
    return context, integrator


def state_arrays(context):
    state = context.getState(getPositions=True, getVelocities=True)
    return (state.getPositions(asNumpy=True).value_in_unit(openmm.unit.nanometer),
            state.getVelocities(asNumpy=True).value_in_unit(openmm.unit.nanometer / openmm.unit.picosecond))


def assert_collision_restart_continues_exactly(context, integrator, force):
    """5 steps, a checkpoint, 6 steps; back to the checkpoint, the same 6 steps: positions and
    velocities equal to the bit, and the last collision the 5th (a collision interval of 2: collisions
    3, 4, 5 at step counts 6, 8, 10)."""
    integrator.step(5)
    checkpoint = context.createCheckpoint()
    integrator.step(6)
    first = state_arrays(context)
    context.loadCheckpoint(checkpoint)
    integrator.step(6)
    second = state_arrays(context)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    assert force.getLastCollisionStats(context)[0] == 5


REQUIRE_OPENCL = os.environ.get("OPENMM_MPC_REQUIRE_OPENCL", "") not in ("", "0")


def opencl_missing():
    """Why the OpenCL device kernels cannot be tested here, or None."""
    from openmm_mpc.backends.native import device

    status = device.device_kernels().get("OpenCL")
    if status != "loaded":
        return f"the OpenCL kernel library is {status}"
    try:
        system = openmm.System()
        system.addParticle(1.0)
        openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("OpenCL"))
    except Exception as error:  # noqa: BLE001 - no device: OpenMMException
        return f"no OpenCL device ({str(error).splitlines()[0]}); apt-get install pocl-opencl-icd gives one on the CPU"
    return None


@pytest.fixture
def opencl_device():
    """Skips the test, saying why, without an OpenCL device; fails it instead where OPENMM_MPC_REQUIRE_OPENCL=1.
    A module uses it for every test with ``pytestmark = pytest.mark.usefixtures("opencl_device")``."""
    missing = opencl_missing()
    if missing is not None:
        if REQUIRE_OPENCL:
            pytest.fail(f"OPENMM_MPC_REQUIRE_OPENCL is set but {missing}")
        pytest.skip(missing)
