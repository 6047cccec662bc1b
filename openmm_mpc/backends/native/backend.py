"""The native backend's pieces for the model builder: buffer table and weight sinks."""

from openmm_mpc.buffer.table import BufferForceTable
from openmm_mpc.backends.native import buffer_force, set_buffer_table, set_particle_weights


class NativeBufferForce(BufferForceTable):
    """The C++ BufferForce behind the shared table interface (set_table, table, grid, force_on)."""

    def __init__(self, geometry, box_x, n_bins=None):
        super().__init__(geometry, box_x, n_bins)
        self.force = buffer_force(self.table, geometry)
        self.force.setName("BufferForce")

    def _apply(self, table, context):
        set_buffer_table(self.force, table, context)


class NativeWeightSink:
    """Pushes per-particle w into a native WeightedLJForce or MPCCollisionForce."""

    def __init__(self, force):
        self.force = force

    def update(self, weights, changed, context):
        set_particle_weights(self.force, weights, context)
