"""Initial state, topology, and the mdtraj analysis functions on data with known answers."""

import mdtraj
import numpy as np
import pytest
from openmm import unit

from openmm_mpc import Scene, build_model
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.analysis.profiles import density_profile, mean_squared_displacement
from openmm_mpc.builder import initial_state


def test_initial_state_has_no_overlaps_zero_momentum_and_the_right_temperature():
    scene = Scene.default()
    positions, velocities = initial_state(scene)
    assert positions.shape == (scene.n_particles, 3)
    box = np.array(scene.box.lengths)
    assert np.all((positions >= 0) & (positions < box))
    delta = positions[:, None] - positions[None]
    delta -= box * np.round(delta / box)
    distance = np.linalg.norm(delta, axis=2)
    np.fill_diagonal(distance, np.inf)
    assert distance.min() > 0.95 * scene.lennard_jones.sigma
    mass = scene.lennard_jones.mass
    assert np.abs(np.sum(mass * velocities, axis=0)).max() < 1e-10
    temperature = mass * np.sum(velocities**2) / (3 * scene.n_particles * BOLTZMANN)
    # 3N = 8379 degrees of freedom: relative standard deviation sqrt(2/3N) = 1.5%; allow 4 of them.
    assert temperature == pytest.approx(scene.state.temperature, rel=4 * np.sqrt(2 / (3 * scene.n_particles)))


def test_topology_reads_as_argon_in_mdtraj():
    model = build_model(Scene.default().replace(backend="reference"))
    topology = mdtraj.Topology.from_openmm(model.topology)
    assert topology.n_atoms == model.scene.n_particles
    assert {atom.element.symbol for atom in topology.atoms} == {"Ar"}
    assert model.system.getNumParticles() == model.scene.n_particles


def synthetic_trajectory(xyz, box, timestep):
    topology = mdtraj.Topology()
    chain = topology.add_chain()
    for _ in range(xyz.shape[1]):
        topology.add_atom("Ar", mdtraj.element.argon, topology.add_residue("AR", chain))
    n_frames = xyz.shape[0]
    return mdtraj.Trajectory(xyz, topology, time=np.arange(n_frames) * timestep,
                             unitcell_lengths=np.tile(box, (n_frames, 1)), unitcell_angles=np.full((n_frames, 3), 90.0))


def test_density_profile_of_a_known_arrangement():
    scene = Scene.default()
    box = np.array(scene.box.lengths)
    rng = np.random.default_rng(1)
    n = 20000
    # Uniform in y, z; in x, twice as dense in the first half of the box.
    x = np.concatenate([rng.uniform(0, box[0] / 2, 2 * n // 3), rng.uniform(box[0] / 2, box[0], n - 2 * n // 3)])
    xyz = np.stack([x, rng.uniform(0, box[1], n), rng.uniform(0, box[2], n)], axis=1)[None].astype(np.float32)
    centers, density = density_profile(synthetic_trajectory(xyz, box, 1.0), scene, n_bins=8)
    density = density.value_in_unit(unit.nanometer**-3)
    mean = n / np.prod(box)
    counts_per_bin = n / 8
    assert np.allclose(density[:4], 4 / 3 * mean, rtol=5 / np.sqrt(counts_per_bin))
    assert np.allclose(density[4:], 2 / 3 * mean, rtol=5 / np.sqrt(counts_per_bin))
    assert centers.value_in_unit(unit.nanometer) == pytest.approx((np.arange(8) + 0.5) * box[0] / 8)


def test_msd_of_ballistic_motion_across_periodic_boundaries():
    """r(t) = r0 + v t, wrapped into the box: MSD(τ) = ⟨v²⟩ τ² exactly, after unwrapping."""
    box = np.array([3.0, 3.0, 3.0])
    rng = np.random.default_rng(2)
    n, frames, timestep = 200, 30, 0.5
    start = rng.uniform(0, 3, (n, 3))
    velocity = rng.normal(0, 0.4, (n, 3))
    times = np.arange(frames) * timestep
    xyz = np.mod(start[None] + velocity[None] * times[:, None, None], box)
    lag, msd = mean_squared_displacement(synthetic_trajectory(xyz.astype(np.float64), box, timestep))
    expected = np.mean(np.sum(velocity**2, axis=1)) * lag.value_in_unit(unit.picosecond) ** 2
    assert np.allclose(msd.value_in_unit(unit.nanometer**2), expected, rtol=1e-5, atol=1e-6)
