"""The native WeightedLJForce's pair virial against the NumPy sum, in a fully atomistic box made
for η by Green–Kubo (issue 14)."""

import numpy as np
import pytest
from openmm import unit

pytest.importorskip("openmm_mpc.backends.native._openmm_mpc_native")

from openmm_mpc import PeriodicBox, Scene, SlabGeometry, build_model  # noqa: E402
from openmm_mpc.transport.campaigns.stress import PressureTensorSampler, pair_virial_numpy, use_native_virial  # noqa: E402


def test_the_native_virial_of_an_lj_liquid_equals_the_numpy_sum():
    scene = Scene.default().replace(box=PeriodicBox(3.4, 3.4, 3.4), geometry=SlabGeometry(3.4, 0.0), platform="CPU")
    model = build_model(scene)
    plain = model.lj_force.getName()  # the System deletes the force it removes: keep only its name
    force = use_native_virial(model)
    assert force is not None and model.lj_force is force
    simulation = model.create_simulation()
    simulation.step(200)  # melt the lattice: no pair comes near the cap (0.8 σ) any more
    sampler = PressureTensorSampler(model, simulation)
    assert sampler.method == "native pair virial"
    positions, velocities, tensor = sampler.sample()
    virial = np.reshape(force.getLastVirial(simulation.context), (3, 3))
    expected = pair_virial_numpy(positions, scene.box.lengths, scene.lennard_jones)
    # Both sum the same ~10⁴ pair terms of either sign in double precision, in different orders:
    # agreement to 1e-9 of the largest entry (the diagonal, ~ N k_B T) is rounding.
    np.testing.assert_allclose(virial, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
    assert plain == "LennardJones" and all(
        model.system.getForce(i).getName() != "LennardJones" for i in range(model.system.getNumForces()))
