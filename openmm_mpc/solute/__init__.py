"""A solute the user brings: any OpenMM System of a molecule, always atomistic, solvated in a scene's
coupled LJ–MPC solvent (:class:`Solute`, :func:`solvate`; docs/theory.md §10)."""

from openmm_mpc.solute.part import Solute


def solvate(system, topology, positions, scene=None, geometry=None, sigma=None, epsilon=None, follow_interval=10,
            backend=None):
    """Solvate a molecule in a scene's coupled solvent; returns the :class:`~openmm_mpc.model.CoupledModel`.

    The molecule is placed with its centre of mass at the region's centre, the solvent that overlaps
    it is removed (closer than (σ_i + σ_solvent)/2 to a solute particle i), and the region follows it.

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
        MD steps between moves of the region onto the solute's centre of mass; 0: it stays. Default 10
        (each move costs about one MD step of the 3,600-particle example in Python; the solute drifts
        about 0.02 nm in 10 steps of 0.01 ps).
    backend : str or None
        "auto", "reference", "native"; default None: the scene's.

    Example
    -------
    >>> model = solvate(system, topology, positions, geometry=SphereGeometry(1.2, 0.7))  # doctest: +SKIP
    >>> model.create_simulation().step(100)  # doctest: +SKIP
    """
    from openmm_mpc.model import CoupledModel
    from openmm_mpc.scene.scene import Scene

    scene = Scene.default() if scene is None else scene
    changes = {"solute": Solute(system, topology, positions, sigma, epsilon, follow_interval)}
    if geometry is not None:
        changes["geometry"] = geometry
    return CoupledModel(scene.replace(**changes), backend)


__all__ = ["Solute", "solvate"]
