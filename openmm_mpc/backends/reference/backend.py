"""The reference backend: stock OpenMM forces (CustomNonbondedForce, CustomCompoundBondForce) and NumPy collisions."""

from openmm_mpc.backends.reference.forces import BufferForce, weighted_lj_force


class LJWeightSink:
    """Pushes per-particle w into the CustomNonbondedForce (only the changed ones)."""

    def __init__(self, force):
        self.force = force

    def update(self, weights, changed, context):
        # OpenMM has no vectorised setter: the loop runs over changed particles only.
        for index in changed.tolist():
            self.force.setParticleParameters(index, [weights[index]])
        self.force.updateParametersInContext(context)


class ReferenceBackend:
    """Stock OpenMM forces; w is a per-particle parameter refreshed by the coupling driver, which
    also performs the collision in NumPy (:mod:`openmm_mpc.backends.reference.collision`)."""

    name = "reference"
    collides_in_driver = True
    #: No streaming integrator: it needs the native forces (VerletIntegrator for every particle).
    streams = False

    def lj_force(self, scene, weights):
        force = weighted_lj_force(scene.lennard_jones, weights)
        return force, None if scene.weights_fixed else LJWeightSink(force)

    def collision_force(self, scene, weights):
        return None, None

    @staticmethod
    def set_region(force, geometry, context):
        """Nothing to do: the LJ force holds w per particle, which the driver refreshes from the geometry."""

    def buffer_force(self, scene):
        return BufferForce(scene.geometry, scene.box.lengths, scene.n_particles)
