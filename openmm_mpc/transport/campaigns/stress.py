"""The pressure tensor of a fully atomistic LJ box, for η by Green–Kubo.

P_αβ = (Σ_i m v_iα v_iβ + Σ_{i<j} r_ij,α F_ij,β) / V. The pair virial comes from the native
WeightedLJForce (``getLastVirial``, computed in the same pass as the forces), which
:func:`use_native_virial` puts into the model in place of its NonbondedForce (w ≡ 1: the same
forces); without the plugin it is summed in NumPy over a periodic k-d tree, uncapped like the
NonbondedForce it stands beside. η uses the five independent shear components of the traceless
pressure tensor, P_xy, P_xz, P_yz, (P_xx − P_yy)/2 and (P_yy − P_zz)/2: in an isotropic fluid
each has the autocorrelation of P_xy (the last two are P_x'y' in frames turned by 45° about z and x),
so averaging them uses all the stress the run holds.
"""

import numpy as np
from openmm import unit
from scipy.spatial import cKDTree

SHEAR_COMPONENTS = ("xy", "xz", "yz", "(xx-yy)/2", "(yy-zz)/2")


def shear_components(tensor):
    """The five shear components of pressure tensors ``tensor`` (..., 3, 3) as (..., 5)."""
    tensor = np.asarray(tensor, dtype=float)
    symmetric = 0.5 * (tensor + np.swapaxes(tensor, -1, -2))
    return np.stack([symmetric[..., 0, 1], symmetric[..., 0, 2], symmetric[..., 1, 2],
                     0.5 * (tensor[..., 0, 0] - tensor[..., 1, 1]), 0.5 * (tensor[..., 1, 1] - tensor[..., 2, 2])],
                    axis=-1)


def kinetic_tensor(velocities, masses):
    """Σ_i m_i v_iα v_iβ (3, 3), amu nm²/ps² = kJ/mol."""
    velocities = np.asarray(velocities, dtype=float)
    return np.einsum("i,ia,ib->ab", np.asarray(masses, dtype=float), velocities, velocities)


def pair_virial_numpy(positions, box, lj):
    """Σ_{i<j} r_ij ⊗ F_ij (3, 3), kJ/mol, of LJ truncated at ``lj.cutoff`` (w ≡ 1, uncapped)."""
    box = np.asarray(box, dtype=float)
    wrapped = np.mod(positions, box)
    pairs = cKDTree(wrapped, boxsize=box).query_pairs(lj.cutoff, output_type="ndarray")
    delta = wrapped[pairs[:, 0]] - wrapped[pairs[:, 1]]
    delta -= box * np.round(delta / box)
    r2 = np.sum(delta * delta, axis=1)
    s6 = (lj.sigma**2 / r2) ** 3
    magnitude = 24 * lj.epsilon * (2 * s6 * s6 - s6) / r2  # F_ij = magnitude · r_ij
    return np.einsum("p,pa,pb->ab", magnitude, delta, delta)


def use_native_virial(model):
    """Put a native WeightedLJForce with w ≡ 1 in place of the NonbondedForce of a fully atomistic ``model``.

    Call before the Simulation is made. Returns the force (its ``getLastVirial``), or None where
    the plugin is not built or the model is not fully atomistic (then nothing changes).
    """
    from openmm_mpc.backends import native_available

    if not (model.fully_atomistic and native_available()):
        return None
    from openmm_mpc.backends.native import weighted_lj_force

    system = model.system
    name = model.lj_force.getName()  # getForce returns a new proxy each time: find it by its name
    index = next(i for i in range(system.getNumForces()) if system.getForce(i).getName() == name)
    system.removeForce(index)  # deletes the NonbondedForce: model.lj_force must not be used before it is replaced
    force = weighted_lj_force(model.scene.lennard_jones, model.scene.execution.neighbor_list_skin,
                              weights=np.ones(model.scene.n_particles))
    system.addForce(force)
    model.lj_force = force
    return force


class PressureTensorSampler:
    """Pressure tensors of a running fully atomistic LJ simulation, one per call.

    Parameters
    ----------
    model : CoupledModel
        Fully atomistic; after :func:`use_native_virial` where the plugin is built.
    simulation : openmm.app.Simulation
        Built from ``model.system``.
    """

    def __init__(self, model, simulation):
        self.model = model
        self.simulation = simulation
        self.native = model.lj_force if hasattr(model.lj_force, "getLastVirial") else None
        if self.native is not None and not self.native.getKernelName(simulation.context).startswith("host code"):
            self.native = None  # a device kernel computes no virial: the NumPy sum instead
        self.box = np.asarray(model.scene.box.lengths, dtype=float)
        self.volume = float(np.prod(self.box))

    @property
    def method(self):
        return "native pair virial" if self.native is not None else "NumPy k-d tree pair virial"

    def sample(self):
        """(positions nm, velocities nm/ps, pressure tensor kJ/(mol nm³)) of the current state.

        The native virial is that of a force evaluation at the current positions (asking for the
        forces makes one), not of the step before.
        """
        state = self.simulation.context.getState(getPositions=True, getVelocities=True,
                                                 getForces=self.native is not None)
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        if self.native is not None:
            virial = np.reshape(self.native.getLastVirial(self.simulation.context), (3, 3))
        else:
            virial = pair_virial_numpy(positions, self.box, self.model.scene.lennard_jones)
        tensor = (kinetic_tensor(velocities, self.model.masses) + virial) / self.volume
        return positions, velocities, tensor
