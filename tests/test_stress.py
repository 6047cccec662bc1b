"""The pressure tensor for η by Green–Kubo (issue 14): its five shear components, the NumPy pair
virial against a direct pair sum, and a pure-LJ scene in a box that is no whole number of cells."""

import numpy as np
import pytest

from openmm_mpc import LennardJones, PeriodicBox, Scene, SlabGeometry
from openmm_mpc.transport.campaigns.stress import kinetic_tensor, pair_virial_numpy, shear_components


def rotation_about(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    i, j = [k for k in range(3) if k != axis]
    rotation = np.eye(3)
    rotation[i, i], rotation[i, j], rotation[j, i], rotation[j, j] = c, -s, s, c
    return rotation


def test_the_normal_stress_differences_are_shear_stresses_in_turned_frames():
    tensor = np.random.default_rng(3).normal(size=(3, 3))
    tensor = tensor + tensor.T
    components = shear_components(tensor)
    np.testing.assert_allclose(components[:3], [tensor[0, 1], tensor[0, 2], tensor[1, 2]], rtol=0, atol=1e-15)
    # (P_xx − P_yy)/2 is −P_x'y' after a 45° turn about z, (P_yy − P_zz)/2 is −P_y'z' after one about x.
    for axis, (i, j), value in ((2, (0, 1), components[3]), (0, (1, 2), components[4])):
        rotation = rotation_about(axis, np.pi / 4)
        turned = rotation.T @ tensor @ rotation
        assert value == pytest.approx(-turned[i, j], abs=1e-14)


def test_the_numpy_pair_virial_is_the_sum_over_pairs_within_the_cutoff():
    lj = LennardJones.argon()
    box = np.array([2.0, 2.1, 2.2])
    rng = np.random.default_rng(5)
    positions = rng.uniform(0.0, 1.0, size=(60, 3)) * box
    expected = np.zeros((3, 3))
    for i in range(len(positions)):  # the O(N²) definition, minimum image
        for j in range(i + 1, len(positions)):
            delta = positions[i] - positions[j]
            delta -= box * np.round(delta / box)
            r = np.linalg.norm(delta)
            if r < lj.cutoff:
                s6 = (lj.sigma / r) ** 6
                expected += np.outer(delta, 24 * lj.epsilon * (2 * s6 * s6 - s6) / r**2 * delta)
    # Random points overlap (r < σ/2: pair forces of 1e6): relative 1e-12 of the largest entry.
    np.testing.assert_allclose(pair_virial_numpy(positions, box, lj), expected, rtol=1e-12,
                               atol=1e-12 * np.abs(expected).max())


def test_the_kinetic_tensor_is_the_mass_weighted_velocity_product():
    velocities = np.array([[1.0, 2.0, 0.0], [0.0, -1.0, 3.0]])
    masses = np.array([2.0, 5.0])
    expected = 2.0 * np.outer(velocities[0], velocities[0]) + 5.0 * np.outer(velocities[1], velocities[1])
    np.testing.assert_array_equal(kinetic_tensor(velocities, masses), expected)


def test_a_scene_without_mpc_takes_a_box_of_any_edge_and_one_with_mpc_does_not():
    scene = Scene.default().replace(box=PeriodicBox(5.0, 5.0, 5.0), geometry=SlabGeometry(5.0, 0.0))
    assert not scene.has_mpc and scene.n_particles == round(scene.state.number_density * 125)
    with pytest.raises(ValueError, match="cell_size: box x = 5.0 nm is not a whole number of MPC cells"):
        Scene.default().replace(box=PeriodicBox(5.0, 5.0, 5.0))
