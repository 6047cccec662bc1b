"""The seam between the model and a backend: what a backend must answer, and nothing else.

A backend turns the validated parts of a :class:`~openmm_mpc.scene.scene.Scene` into OpenMM
forces. The model asks it for each force the scene needs and never asks which backend it is.
"""

from typing import Protocol


class WeightSink(Protocol):
    """Something that holds per-particle w and must be told when they change."""

    def update(self, weights, changed, context):
        """Push the new ``weights`` (indices ``changed`` differ) into the force and ``context``."""


class Backend(Protocol):
    """What the model asks of a backend.

    Attributes
    ----------
    name : str
        As in ``ExecutionSettings.backend``: "reference" or "native".
    collides_in_driver : bool
        True when the collision (and the thermostat passes) are done between steps by the
        coupling driver in NumPy, not by a force in the Context.
    stock_cutoff_forces : bool
        True when the backend's forces include stock OpenMM nonbonded forces with a cutoff (OpenMM's
        CPU platform then refuses nonbonded forces without one, e.g. a solute's).
    """

    name: str
    collides_in_driver: bool
    stock_cutoff_forces: bool

    def lj_force(self, scene, weights):
        """``(force, sink)``: the weighted LJ force for the initial per-particle ``weights`` and the
        :class:`WeightSink` that must receive later w (None when the force needs none)."""

    def solute_lj_force(self, scene, weights, solute_indices, lj_force):
        """``(force, sink)``: the solute–solvent LJ pairs of ``scene.solute`` (particles ``solute_indices``)
        as a new force, or ``(None, None)`` where ``lj_force`` (this backend's) takes them on itself."""

    def collision_force(self, scene, weights):
        """``(force, sink)``: the collision as a force in the Context, or ``(None, None)`` when the
        driver collides."""

    def set_region(self, force, geometry, context):
        """Give ``force`` (one this backend made) the placed ``geometry`` in ``context``, where the
        force evaluates w from it (:func:`openmm_mpc.run.region.set_region`)."""

    def buffer_force(self, scene, n_particles=None):
        """The buffer force (on ``n_particles``, default the scene's) as a :class:`~openmm_mpc.buffer.table.BufferForceTable`."""
