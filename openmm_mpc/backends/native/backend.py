"""The native backend: the plugin's forces for the model, with the buffer table and weight sinks."""

from openmm_mpc.backends.native import (_set_region, as_native, buffer_force, collision_force, set_buffer_table, set_particle_weights,
                                        streaming_integrator, weighted_lj_force)
from openmm_mpc.buffer.motion_correction import motion_correction_field
from openmm_mpc.buffer.table import BufferForceTable


class NativeBufferForce(BufferForceTable):
    """The C++ BufferForce behind the shared table interface (set_table, table, grid, force_on)."""

    def __init__(self, geometry, box_lengths, n_bins=None, remove_net_force=False, motion_correction_time=0.0,
                 motion_correction_shape="table", core_reach=0.0):
        super().__init__(geometry, box_lengths, n_bins, core_reach)
        self.force = buffer_force(self.table, geometry, remove_net_force, core_reach)
        #: τ (ps) of the correction U = τ v·G for the region's velocity v (0: none).
        self.motion_correction_time = float(motion_correction_time)
        self.set_motion_correction_shape(motion_correction_shape)

    def set_motion_correction_shape(self, shape, context=None):
        """The shape of the correction's field G (a name of openmm_mpc.buffer.motion_correction, checked
        by the scene), derived from the table and the geometry again whenever either changes."""
        #: The shape's name ('table': G = F).
        self.motion_correction_shape = shape
        self._push_field()
        if context is not None:
            self.force.updateParametersInContext(context)

    def _push_field(self, table=None):
        self.force.setMotionCorrectionTable(motion_correction_field(
            self.motion_correction_shape, self.table if table is None else table, self.grid, self.geometry,
            self.box_lengths, self.core_reach))
        self._field_key = self._field_key_of(self.geometry)

    def _field_key_of(self, geometry):
        """What the field depends on besides the table: a sphere's table is in r, so its centre is not."""
        return (self.motion_correction_shape, geometry.inner_distance, geometry.buffer_width,
                geometry.center if geometry.periodic_coordinate else None)

    def set_region_velocity(self, velocity, step, context=None):
        """The region's velocity v (nm/ps, 3 components) for the motion correction, measured at MD step
        ``step``; nothing when τ = 0."""
        if self.motion_correction_time == 0.0:
            return
        self.region_velocity = tuple(float(component) for component in velocity)
        self.moved_at_step = step
        self.force.setMotionCorrection(self.motion_correction_time, *self.region_velocity)
        if context is not None:
            self.force.updateParametersInContext(context)

    def _apply(self, table, context):
        self._push_field(table)  # before the table's push into the Context: both go in at once
        set_buffer_table(self.force, table, context)

    def _apply_geometry(self, geometry, context):
        _set_region(self.force, geometry)
        if self._field_key_of(geometry) != self._field_key:  # not on every move of a following sphere
            self._push_field()
        if context is not None:
            self.force.updateParametersInContext(context)


class NativeWeightSink:
    """Pushes per-particle w into a native WeightedLJForce or MPCCollisionForce."""

    def __init__(self, force):
        self.force = force

    def update(self, weights, changed, context):
        set_particle_weights(self.force, weights, context)


class NativeBackend:
    """The C++ forces: where w follows from position they evaluate it themselves (nothing to
    refresh); per-particle w that change are pushed in by the driver through a sink; the collision
    and the thermostat passes run inside the Context."""

    name = "native"
    collides_in_driver = False
    stock_cutoff_forces = False
    #: It has the MPCStreamingIntegrator (for w from a region).
    streams = True

    @staticmethod
    def streaming_integrator(time_step, momentum_removal, foreign_forces_on_solute=False, solute_system=None):
        return streaming_integrator(time_step, momentum_removal=momentum_removal,
                                    foreign_forces_on_solute=foreign_forces_on_solute, solute_system=solute_system)

    @staticmethod
    def _weight_source(scene, weights):
        return {"weights": weights} if scene.identity.per_particle else {"geometry": scene.geometry}

    @staticmethod
    def _sink(scene, force):
        return NativeWeightSink(force) if scene.identity.per_particle and not scene.weights_fixed else None

    def lj_force(self, scene, weights):
        force = weighted_lj_force(scene.lennard_jones, scene.execution.neighbor_list_skin,
                                  **self._weight_source(scene, weights))
        return force, self._sink(scene, force)

    def solute_lj_force(self, scene, weights, solute_indices, lj_force):
        """The solute's pairs with the solvent are the WeightedLJForce's own (``setSoluteParticles``):
        nothing to add, no sink (the solute's w is fixed at 1 in the force)."""
        solute = scene.solute
        lj_force.setSoluteParticles([int(i) for i in solute_indices], solute.sigma.tolist(), solute.epsilon.tolist())
        return None, None

    def collision_force(self, scene, weights):
        force = collision_force(scene.collision, scene.run.seed, **self._weight_source(scene, weights))
        if scene.solute is not None:  # always atomistic: it never collides (the solute's particles come first)
            force.setNonCollidingParticles(list(range(scene.solute.n_particles)))
        return force, self._sink(scene, force)

    @staticmethod
    def set_region(force, geometry, context):
        """Give a force that evaluates w from the geometry the placed ``geometry``, in ``context`` too
        (per-particle w are the driver's to refresh)."""
        force = as_native(force)
        if force.usesGeometry():
            _set_region(force, geometry)
            force.updateParametersInContext(context)

    def buffer_force(self, scene, n_particles=None):
        return NativeBufferForce(scene.geometry, scene.box.lengths, remove_net_force=scene.removes_buffer_net_force,
                                 motion_correction_time=scene.buffer_motion_correction_time,
                                 motion_correction_shape=scene.buffer_motion_correction_shape,
                                 core_reach=scene.buffer_core_reach)
