"""The weighted LJ and buffer forces' device kernels on OpenCL against the host code on Reference.

Skipped, with the reason, where there is no OpenCL device or the OpenCL kernel library was not
built; failed instead where OPENMM_MPC_REQUIRE_OPENCL=1 (CI, which installs pocl).

Tolerances. Both platforms get the same float32-representable positions, so the only differences
are the arithmetic. In double precision the device computes in double and accumulates each
particle's force in OpenMM's 64-bit fixed point (2⁻³² kJ/mol/nm ≈ 2.3e-10 absolute, 1e-12 of the
largest |F| ≈ 1e3 here) after summing its pairs in another order than the CPU's half list (≈ 1e-14
relative): forces within 1e-9 of max|F|, the energy within 1e-9 relative. In single and mixed
precision it computes in float, as OpenMM's own nonbonded forces do: the repulsive r⁻¹³ term turns
a float rounding of r (2⁻²⁴) into 13 × 6e-8 ≈ 8e-7 of a pair's force, and a particle sums ~50
pairs that partly cancel: 1e-5 of max|F| (1.6e-6 measured); the energy is summed in float per pair:
1e-5 relative (2e-7 measured).
"""

import numpy as np
import openmm
import pytest

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from native_helpers import make_system, opencl_device  # noqa: E402,F401 - opencl_device: the fixture

from openmm_mpc import SlabGeometry, SphereGeometry  # noqa: E402
from openmm_mpc.scene.parts import LennardJones  # noqa: E402

pytestmark = pytest.mark.usefixtures("opencl_device")

BOX = np.array([5.0, 4.0, 4.5])
LJ = LennardJones.argon()
SOLUTE = ([3, 10, 500, 501], [0.30, 0.40, 0.50, 0.34], [1.2, 0.5, 0.8, 0.99])
FORCE_TOLERANCE = {"double": 1e-9, "single": 1e-5, "mixed": 1e-5}
ENERGY_TOLERANCE = {"double": 1e-9, "single": 1e-5, "mixed": 1e-5}


def liquid(seed=1):
    """A jittered simple-cubic lattice at the LJ liquid's spacing (0.34 nm): every pair distance > 0.2 nm."""
    rng = np.random.default_rng(seed)
    cells = [np.arange(int(length / 0.34)) for length in BOX]
    lattice = np.stack(np.meshgrid(*cells, indexing="ij"), -1).reshape(-1, 3) * 0.34
    positions = np.mod(lattice + rng.normal(0, 0.03, lattice.shape), BOX)
    return positions.astype(np.float32).astype(float)


def lj_force(mode, n):
    geometry = {"slab": SlabGeometry(1.2, 0.7, center=2.5), "sphere": SphereGeometry(0.8, 0.6, center=(2.5, 2.0, 2.2)),
                "solute": SlabGeometry(1.2, 0.7, center=2.5)}.get(mode)
    weights = None
    if mode == "weights":
        weights = np.random.default_rng(2).uniform(-0.3, 1.0, n).clip(0.0, 1.0)  # a quarter exactly 0
    force = native.weighted_lj_force(LJ, 0.05, geometry=geometry, weights=weights)
    if mode == "solute":
        force.setSoluteParticles(*SOLUTE)
    return force


def evaluate(force, positions, platform, precision=None):
    """(forces, energy, kernel name) of ``force`` alone, on ``platform``."""
    system = make_system(np.full(len(positions), LJ.mass), BOX, [force])
    properties = {"Precision": precision} if precision else {}
    context = openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName(platform),
                             properties)
    context.setPositions(positions)
    state = context.getState(getForces=True, getEnergy=True)
    forces = state.getForces(asNumpy=True).value_in_unit(openmm.unit.kilojoule_per_mole / openmm.unit.nanometer)
    energy = state.getPotentialEnergy().value_in_unit(openmm.unit.kilojoule_per_mole)
    (kernel,) = native.kernels_in(context).values()
    return forces, energy, kernel


@pytest.mark.parametrize("precision", ["double", "single", "mixed"])
@pytest.mark.parametrize("mode", ["slab", "sphere", "weights", "solute"])
def test_weighted_lj_matches_host(mode, precision):
    positions = liquid()
    expected, expected_energy, host = evaluate(lj_force(mode, len(positions)), positions, "Reference")
    got, energy, kernel = evaluate(lj_force(mode, len(positions)), positions, "OpenCL", precision)
    assert host.startswith("host code")
    assert kernel.startswith(f"common-compute weighted LJ kernel ({precision} precision")
    scale = np.max(np.abs(expected))
    assert scale > 100.0 and abs(expected_energy) > 100.0  # a liquid's forces, not a few stray pairs
    assert np.max(np.abs(got - expected)) <= FORCE_TOLERANCE[precision] * scale
    assert abs(energy - expected_energy) <= ENERGY_TOLERANCE[precision] * abs(expected_energy)


@pytest.mark.parametrize("mode", ["slab", "weights"])
def test_particles_with_zero_weight_feel_nothing(mode):
    positions = liquid()
    expected, _, _ = evaluate(lj_force(mode, len(positions)), positions, "Reference")
    got, _, _ = evaluate(lj_force(mode, len(positions)), positions, "OpenCL", "double")
    free = np.all(expected == 0.0, axis=1)
    assert 100 < free.sum() < len(positions) - 100
    np.testing.assert_array_equal(got[free], 0.0)


def test_region_moved_in_the_context():
    """updateParametersInContext with a new slab: the device forces follow it (and equal the host's there)."""
    positions = liquid()
    force = lj_force("slab", len(positions))
    system = make_system(np.full(len(positions), LJ.mass), BOX, [force])
    context = openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("OpenCL"),
                             {"Precision": "double"})
    context.setPositions(positions)
    force.setSlabGeometry(1.0, 1.2, 0.7)
    force.updateParametersInContext(context)
    got = context.getState(getForces=True).getForces(asNumpy=True)._value
    moved = native.weighted_lj_force(LJ, 0.05, geometry=SlabGeometry(1.2, 0.7, center=1.0))
    expected, _, _ = evaluate(moved, positions, "Reference")
    assert np.max(np.abs(got - expected)) <= 1e-9 * np.max(np.abs(expected))


def test_energy_is_conserved_on_the_device():
    """Pure LJ (w = 1 everywhere) in NVE on OpenCL, double precision: the kernel's forces are the energy's
    gradient. Δt = 2 fs is 1e-3 of argon's LJ time: Verlet's energy error stays at O(1e-5) of the kinetic
    energy (3.6e-5 measured, the same on Reference); forces inconsistent with the energy (a pair
    counted once for the force and twice for the energy, a cell missed) drift by orders more."""
    positions = liquid()
    n = len(positions)
    force = lj_force("weights", n)
    force.setParticleWeights(np.ones(n))
    system = make_system(np.full(n, LJ.mass), BOX, [force])
    integrator = openmm.VerletIntegrator(0.002)
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("OpenCL"), {"Precision": "double"})
    context.setPositions(positions)  # (not minimized: OpenMM 8.6.1's device minimizer crashes on pocl)
    context.setVelocitiesToTemperature(150.0, 7)

    def energies():
        state = context.getState(getEnergy=True)
        return (state.getKineticEnergy()._value, state.getPotentialEnergy()._value)

    integrator.step(100)
    kinetic, potential = energies()
    start = kinetic + potential
    drift = 0.0
    for _ in range(10):
        integrator.step(50)
        drift = max(drift, abs(sum(energies()) - start))
    assert drift <= 2e-4 * kinetic
