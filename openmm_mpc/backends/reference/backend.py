"""The reference backend: stock OpenMM forces (CustomNonbondedForce, CustomCompoundBondForce) and NumPy collisions."""

from openmm_mpc.backends.reference.forces import BufferForce, solute_lj_force, weighted_lj_force


class LJWeightSink:
    """Pushes per-particle w into the CustomNonbondedForce (only the changed ones)."""

    def __init__(self, force):
        self.force = force

    def update(self, weights, changed, context):
        # OpenMM has no vectorised setter: the loop runs over changed particles only.
        for index in changed.tolist():
            self.force.setParticleParameters(index, [weights[index]])
        self.force.updateParametersInContext(context)


class SoluteLJWeightSink:
    """Pushes the solvent's w into the solute–solvent CustomNonbondedForce (w, σ, ε per particle); the
    driver holds the solute's w at 1, so its entries never change."""

    def __init__(self, force, lj):
        self.force, self.sigma, self.epsilon = force, lj.sigma, lj.epsilon

    def update(self, weights, changed, context):
        for index in changed.tolist():
            self.force.setParticleParameters(index, [weights[index], self.sigma, self.epsilon])
        self.force.updateParametersInContext(context)


class ReferenceBackend:
    """Stock OpenMM forces; w is a per-particle parameter refreshed by the coupling driver, which
    also performs the collision in NumPy (:mod:`openmm_mpc.backends.reference.collision`)."""

    name = "reference"
    collides_in_driver = True
    stock_cutoff_forces = True  # the LJ is a CustomNonbondedForce with a cutoff
    #: No streaming integrator: it needs the native forces (VerletIntegrator for every particle).
    streams = False

    def lj_force(self, scene, weights):
        force = weighted_lj_force(scene.lennard_jones, weights)
        return force, None if scene.weights_fixed else LJWeightSink(force)

    def solute_lj_force(self, scene, weights, solute_indices, lj_force):
        """A second CustomNonbondedForce for the solute–solvent pairs (``lj_force``, the solvent's, holds
        the solute at w = 0, so its pairs there are zero)."""
        force = solute_lj_force(scene.lennard_jones, weights, solute_indices, scene.solute.sigma,
                                scene.solute.epsilon)
        return force, None if scene.weights_fixed else SoluteLJWeightSink(force, scene.lennard_jones)

    def collision_force(self, scene, weights):
        return None, None

    @staticmethod
    def set_region(force, geometry, context):
        """Nothing to do: the LJ force holds w per particle, which the driver refreshes from the geometry."""

    def buffer_force(self, scene, n_particles=None):
        """The buffer force on ``n_particles`` (default: the scene's; more with a solute)."""
        if scene.removes_buffer_net_force:
            # A CustomCompoundBondForce acts on each particle alone: it cannot see the layer's sum.
            raise ValueError("region_change.remove_buffer_net_force: needs the native backend (the reference "
                             "backend's buffer force is a per-particle custom force); use backend='native'")
        if scene.buffer_motion_correction_time != 0.0:
            raise ValueError("region_change.motion_correction_time: needs the native backend; use backend='native'")
        return BufferForce(scene.geometry, scene.box.lengths, scene.n_particles if n_particles is None else n_particles,
                           core_reach=scene.buffer_core_reach)
