"""g(r) on arrangements with known answers: the ideal gas and the simple cubic lattice."""

import mdtraj
import numpy as np
import pytest
from openmm import unit

from openmm_mpc import Scene, SlabGeometry
from openmm_mpc.analysis.structure import radial_distribution, slab_centers


def trajectory_of(xyz, box):
    topology = mdtraj.Topology()
    chain = topology.add_chain()
    for _ in range(xyz.shape[1]):
        topology.add_atom("Ar", mdtraj.element.argon, topology.add_residue("AR", chain))
    n_frames = xyz.shape[0]
    return mdtraj.Trajectory(np.asarray(xyz, dtype=np.float32), topology, unitcell_lengths=np.tile(box, (n_frames, 1)),
                             unitcell_angles=np.full((n_frames, 3), 90.0))


def ideal_gas(n_frames=40, n_particles=400, box=(4.0, 5.0, 6.0), seed=7):
    rng = np.random.default_rng(seed)
    box = np.array(box)
    # Some points outside the box: g must not depend on how the coordinates are wrapped.
    return trajectory_of(rng.uniform(-0.5, 1.5, (n_frames, n_particles, 3)) * box, box), box


def test_ideal_gas_is_one_within_its_pair_count_statistics_and_the_block_error_matches_them():
    trajectory, box = ideal_gas()
    result = radial_distribution(trajectory, r_max=1.5, n_bins=15, n_blocks=5)
    n, frames = trajectory.n_atoms, trajectory.n_frames
    expected = frames * n * (n - 1) / np.prod(box) * result.shell_volumes  # (centre, other) pairs per bin
    # All particles are centres, so each unordered pair is counted twice: the count is 2 × (a binomial of
    # mean expected/2), variance 2 × expected, relative standard deviation sqrt(2/expected).
    sigma = np.sqrt(2.0 / expected)
    assert np.all(np.abs(result.g - 1.0) < 4 * sigma)
    # Block errors from 5 blocks scatter by sqrt(1/2) in variance per bin; averaged over 15 bins the
    # ratio of variances is 1 ± 0.18, so [0.5, 1.6] is a > 2.7σ band.
    assert 0.5 < np.mean(result.error**2 / sigma**2) < 1.6
    assert result.number_density == pytest.approx((n - 1) / np.prod(box))
    np.testing.assert_allclose(result.r.value_in_unit(unit.nanometer), np.arange(15) * 0.1 + 0.05)


def test_ideal_gas_around_a_slab_of_centres_is_one_too():
    trajectory, box = ideal_gas(n_frames=60)
    select = slab_centers(SlabGeometry(1.0, 0.0, center=2.0), 0.5)
    result = radial_distribution(trajectory, r_max=1.5, n_bins=15, centers=select)
    wrapped_x = np.mod(trajectory.xyz[:, :, 0], box[0])
    assert np.array_equal(result.centers_per_frame, np.sum(np.abs(wrapped_x - 2.0) <= 0.5, axis=1))
    n = trajectory.n_atoms
    expected = result.centers_per_frame.sum() * (n - 1) / np.prod(box) * result.shell_volumes
    # Pairs between two centres are counted twice, the others once: variance at most 2 × expected.
    assert np.all(np.abs(result.g - 1.0) < 4 * np.sqrt(2.0 / expected))


def simple_cubic(lattice_constant, cells):
    grid = np.arange(cells) * lattice_constant
    points = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1).reshape(-1, 3)
    return points + 0.1 * lattice_constant, np.full(3, cells * lattice_constant)


def test_simple_cubic_lattice_has_its_first_peak_at_the_lattice_constant_with_six_neighbours():
    a = 0.5
    points, box = simple_cubic(a, 6)
    result = radial_distribution(trajectory_of(np.stack([points, points]), box), r_max=1.2, n_bins=80, n_blocks=2)
    edges = result.edges.value_in_unit(unit.nanometer)
    peak = np.argmax(result.g)
    assert edges[peak] < a <= edges[peak + 1]
    coordination = result.running_coordination_number()
    # Shells of the simple cubic lattice: 6 at a, 12 at a√2, 8 at a√3, 6 at 2a.
    for radius, neighbours in ((0.6, 6), (0.8, 18), (0.9, 26), (1.05, 32)):
        assert coordination[np.searchsorted(edges[1:], radius)] == pytest.approx(neighbours, abs=1e-9)
    assert np.all(result.g[edges[1:] < a - 0.02] == 0)
    assert np.all(result.error == 0)  # identical frames


def test_argument_errors_name_the_parameter():
    trajectory, box = ideal_gas(n_frames=4, n_particles=20)
    with pytest.raises(ValueError, match="r_max"):
        radial_distribution(trajectory, r_max=2.5, n_bins=10, n_blocks=2)
    with pytest.raises(ValueError, match="n_bins"):
        radial_distribution(trajectory, r_max=1.0, n_bins=0, n_blocks=2)
    with pytest.raises(ValueError, match="n_blocks"):
        radial_distribution(trajectory, r_max=1.0, n_bins=10, n_blocks=5)
    with pytest.raises(ValueError, match="centers"):
        radial_distribution(trajectory, r_max=1.0, n_bins=10, centers=[[0]] * 3, n_blocks=2)
    with pytest.raises(ValueError, match="centers"):
        radial_distribution(trajectory, r_max=1.0, n_bins=10, centers=[[25]] * 4, n_blocks=2)
    with pytest.raises(ValueError, match="centers"):
        radial_distribution(trajectory, r_max=1.0, n_bins=10, centers=lambda xyz, lengths: xyz[:, 0] < -1, n_blocks=2)
    with pytest.raises(ValueError, match="half_width"):
        slab_centers(Scene.default().geometry, 0.0)
    skewed = trajectory_of(trajectory.xyz, box)
    skewed.unitcell_angles = np.full((4, 3), 80.0)
    with pytest.raises(ValueError, match="rectangular"):
        radial_distribution(skewed, r_max=1.0, n_bins=10, n_blocks=2)
