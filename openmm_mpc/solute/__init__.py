"""A solute the user brings: any OpenMM System of a molecule, always atomistic, solvated in a scene's
coupled LJ–MPC solvent (:class:`Solute`, :func:`solvate`; docs/theory.md §10)."""

import numbers

from openmm_mpc.solute.part import Solute


def solvate(system, topology, positions, scene=None, geometry=None, sigma=None, epsilon=None, follow_interval=10,
            backend=None):
    """Solvate a molecule in a scene's coupled solvent; returns the :class:`~openmm_mpc.model.CoupledModel`.

    The molecule is placed with its centre of mass at the region's centre, the solvent that overlaps
    it is removed (closer than (σ_i + σ_solvent)/2 to a solute particle i), and the region follows it
    (the scene's ``region_change`` becomes ``FollowAtoms(range(n_solute), follow_interval)``; the
    solute's particles are the first n_solute of the System).

    Parameters
    ----------
    system, topology, positions
        The molecule (:class:`Solute`): an openmm.System, its openmm.app.Topology, positions (nm).
    scene : Scene or None
        The solvent and everything else; default None: :meth:`Scene.default` (an LJ slab).
    geometry : SlabGeometry, SphereGeometry or None
        The region, replacing the scene's; default None: the scene's.
    sigma, epsilon : Quantity, float, array_like or None
        The solute's LJ σ (nm) and ε (kJ/mol) for mixing with the solvent; default None: those of its
        NonbondedForce.
    follow_interval : int
        MD steps between moves of the region onto the solute's centre of mass; 0: the scene's
        ``region_change`` is kept (None: the region stays). Default 10: a move costs about half to one
        MD step of the example's 7,000 particles (positions to Python, the region into every force),
        and a 10-bead polymer drifts about 0.02 nm in 10 steps of 0.01 ps.
    backend : str or None
        "auto", "reference", "native"; default None: the scene's.

    Example
    -------
    >>> model = solvate(system, topology, positions, geometry=SphereGeometry(1.2, 0.7))  # doctest: +SKIP
    >>> model.create_simulation().step(100)  # doctest: +SKIP
    """
    from openmm_mpc.model import CoupledModel
    from openmm_mpc.scene.region_change import FollowAtoms
    from openmm_mpc.scene.scene import Scene

    scene = Scene.default() if scene is None else scene
    solute = Solute(system, topology, positions, sigma, epsilon)
    if isinstance(follow_interval, bool) or not isinstance(follow_interval, numbers.Integral) or follow_interval < 0:
        raise ValueError(f"follow_interval: must be an integer >= 0 (MD steps; 0: the scene's region_change), "
                         f"got {follow_interval!r}")
    changes = {"solute": solute}
    if follow_interval:
        if scene.region_change is not None:
            raise ValueError(f"follow_interval: the scene already changes its region ({scene.region_change!r}); "
                             "pass follow_interval=0 to keep that")
        changes["region_change"] = FollowAtoms(atoms=range(solute.n_particles), interval=follow_interval)
    if geometry is not None:
        changes["geometry"] = geometry
    return CoupledModel(scene.replace(**changes), backend)


__all__ = ["Solute", "solvate"]
