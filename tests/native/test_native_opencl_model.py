"""The coupled model on OpenCL, every force on its device kernel: the run names the kernels, a
checkpoint restart continues exactly, and the profiles agree with the CPU platform's run.

Skipped, with the reason, where there is no OpenCL device or the OpenCL kernel library was not
built; failed instead where OPENMM_MPC_REQUIRE_OPENCL=1 (CI, which installs pocl).
"""

import numpy as np
import openmm
import pytest

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from native_helpers import opencl_device, state_arrays  # noqa: E402,F401 - opencl_device: the fixture

from openmm_mpc import Scene, build_model  # noqa: E402
from openmm_mpc._units import BOLTZMANN  # noqa: E402

pytestmark = pytest.mark.usefixtures("opencl_device")

#: The scene `openmm-mpc run` uses by default, on the native backend.
DEFAULT = Scene.default_with_buffer_force().replace(backend="native")


def test_every_force_runs_on_the_device():
    model = build_model(DEFAULT)
    simulation = model.create_simulation("OpenCL")
    kernels = native.kernels_in(simulation.context)
    assert set(kernels) == {"WeightedLennardJones", "MPCCollision", "BufferForce"}
    for name in kernels.values():
        assert name.startswith("common-compute"), kernels


def test_restart_from_a_checkpoint_continues_exactly():
    """Double precision: 95 steps (3 collisions, passes between them), a checkpoint, 40 steps; back to the
    checkpoint, the same 40 steps (a collision at step 120): positions and velocities equal to the bit."""
    model = build_model(DEFAULT)
    simulation = model.create_simulation("OpenCL", {"Precision": "double"})
    simulation.step(95)
    checkpoint = simulation.context.createCheckpoint()
    simulation.step(40)
    first = state_arrays(simulation.context)
    simulation.context.loadCheckpoint(checkpoint)
    simulation.step(40)
    second = state_arrays(simulation.context)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])


class RegionSampler:
    """Every ``interval`` steps from ``start``: the temperature and the particle count of the LJ core
    (w = 1), the buffer (0 < w < 1) and the MPC fluid (w = 0), w from the model's region."""

    def __init__(self, model, interval, start):
        self.model, self.interval, self.start = model, interval, start
        self.samples = []  # (3 temperatures, 3 counts) per sample

    def describeNextReport(self, simulation):
        steps = self.interval - simulation.currentStep % self.interval
        return {"steps": steps, "periodic": False, "include": ["positions", "velocities"]}

    def report(self, simulation, state):
        if simulation.currentStep < self.start:
            return
        positions = state.getPositions(asNumpy=True).value_in_unit(openmm.unit.nanometer)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(openmm.unit.nanometer / openmm.unit.picosecond)
        weights = self.model.current_weights(positions)
        region = np.where(weights >= 1.0, 0, np.where(weights > 0.0, 1, 2))
        twice_kinetic = np.bincount(region, self.model.masses * np.sum(velocities**2, axis=1), minlength=3)
        counts = np.bincount(region, minlength=3)
        self.samples.append(np.concatenate([twice_kinetic / (3 * counts * BOLTZMANN), counts]))

    def blocks(self, n_blocks):
        """Means of the samples in ``n_blocks`` consecutive blocks: an (n_blocks, 6) array."""
        samples = np.array(self.samples)
        size = len(samples) // n_blocks
        return samples[: size * n_blocks].reshape(n_blocks, size, -1).mean(axis=1)


def test_region_temperatures_and_densities_agree_with_the_cpu_run():
    """3,000 steps (30 ps) from the same start on CPU (streaming integrator, host kernels) and OpenCL
    (single precision, Verlet, device kernels), sampled every 20 steps after 5 ps: each region's mean
    temperature and particle count agree within 4.5 standard errors of their difference, the errors
    from 10 blocks of 2.5 ps each (about 8 collision times: the temperature is decorrelated between
    blocks; the counts less so, which makes the test stricter, not looser). With Welch's t over
    ~18 degrees of freedom the six comparisons fail together by chance in ~0.2% of runs. What it can
    see is limited by the 30 ps: a device LJ with ε 10% low (measured, on the scene without the
    table) moved the core's count by 2.1 and its T by 1.6 standard errors, so it catches a device
    model that is wrong as a whole (a force missing, the region misplaced, heating); the forces
    themselves are held to 1e-9 of the host's in test_native_opencl_forces.py."""
    blocks = {}
    for platform in ("CPU", "OpenCL"):
        model = build_model(DEFAULT)
        simulation = model.create_simulation(platform)
        sampler = RegionSampler(model, 20, start=500)
        simulation.reporters.append(sampler)
        simulation.step(3000)
        blocks[platform] = sampler.blocks(10)
    cpu, device = blocks["CPU"], blocks["OpenCL"]
    error = np.sqrt(cpu.var(axis=0, ddof=1) / len(cpu) + device.var(axis=0, ddof=1) / len(device))
    difference = device.mean(axis=0) - cpu.mean(axis=0)
    assert np.all(cpu.mean(axis=0)[3:] > 300)  # every region holds hundreds of particles
    assert np.all(np.abs(difference) <= 4.5 * error), (difference / error).round(2)
