"""The solute part: a molecule the user brings, always atomistic, merged with the coupled solvent.

A :class:`Solute` holds an OpenMM System, its Topology and positions, and the per-particle LJ
parameters (σ, ε) its pairs with the solvent are mixed from. It validates them once, here; how it is
merged with a scene's solvent is in :mod:`openmm_mpc.solute.merge`.
"""

import os

import numpy as np
import openmm
from openmm import app, unit

from openmm_mpc._units import to_md_array
from openmm_mpc.physics.geometry import minimum_image

#: Forces copied from the solute's System as they are: they act only on the particles they list.
LOCAL_FORCES = (openmm.HarmonicBondForce, openmm.HarmonicAngleForce, openmm.PeriodicTorsionForce,
                openmm.RBTorsionForce, openmm.CMAPTorsionForce, openmm.CustomBondForce, openmm.CustomAngleForce,
                openmm.CustomTorsionForce, openmm.CustomCompoundBondForce, openmm.CustomCentroidBondForce,
                openmm.CustomExternalForce)
#: Forces over every particle, which the merge restricts to the solute (openmm_mpc.solute.merge).
GLOBAL_FORCES = (openmm.NonbondedForce, openmm.CustomNonbondedForce)
#: Forces left out: the model removes the centre-of-mass motion itself where it must.
DROPPED_FORCES = (openmm.CMMotionRemover,)


def _force_kinds(system):
    """TypeError naming ``system`` for a force the merge cannot keep exact (e.g. a GB model, a barostat)."""
    allowed = LOCAL_FORCES + GLOBAL_FORCES + DROPPED_FORCES
    for force in system.getForces():
        if not isinstance(force, allowed):
            raise TypeError(f"system: the solute's {type(force).__name__} is not supported (it acts on every "
                            f"particle or changes the box); allowed: {sorted(c.__name__ for c in allowed)}")


def _lj_parameters(system, sigma, epsilon, n):
    """Per-particle σ (nm) and ε (kJ/mol): the declared ones, else those of the System's NonbondedForce."""
    if sigma is None and epsilon is None:
        nonbonded = [force for force in system.getForces() if isinstance(force, openmm.NonbondedForce)]
        if not nonbonded:
            raise ValueError("sigma: the solute's System has no NonbondedForce to take LJ parameters from; "
                             "give sigma (nm) and epsilon (kJ/mol), one value or one per particle")
        values = np.array([[p[1].value_in_unit(unit.nanometer), p[2].value_in_unit(unit.kilojoule_per_mole)]
                           for p in map(nonbonded[0].getParticleParameters, range(n))]).reshape(n, 2)
        sigma, epsilon = values[:, 0], values[:, 1]
    elif sigma is None or epsilon is None:
        raise ValueError(f"{'sigma' if sigma is None else 'epsilon'}: give sigma and epsilon together")
    sigma = np.broadcast_to(to_md_array(sigma, unit.nanometer, "sigma"), (n,)).astype(float) \
        if np.size(sigma) in (1, n) else None
    epsilon = np.broadcast_to(to_md_array(epsilon, unit.kilojoule_per_mole, "epsilon"), (n,)).astype(float) \
        if np.size(epsilon) in (1, n) else None
    for name, values in (("sigma", sigma), ("epsilon", epsilon)):
        if values is None:
            raise ValueError(f"{name}: need one value or one per solute particle ({n})")
        if not np.all(np.isfinite(values)) or np.any(values < 0):
            raise ValueError(f"{name}: solute values must be finite and >= 0")
    # A particle without LJ (ε = 0, σ often 0 then) takes part in mixing with σ_ij = σ_solvent / 2, ε_ij = 0.
    return sigma, epsilon


class Solute:
    """A molecule, always atomistic (w = 1), to be solvated in a scene's coupled LJ–MPC solvent.

    Its own forces (bonded, and nonbonded restricted to the solute) are kept as they are; its pairs
    with the solvent are LJ by Lorentz–Berthelot mixing of its own per-particle σ, ε with the
    solvent's, weighted by the solvent's w (docs/theory.md §10). It is placed with its centre of
    mass at the region's centre and must fit inside the region's atomistic core. Its particles come
    first in the merged System (0 … n − 1): the region follows it with the scene's
    ``region_change=FollowAtoms(range(n), interval)`` (what :func:`~openmm_mpc.solute.solvate` sets).

    Parameters
    ----------
    system : openmm.System
        The solute alone. Forces kept: bonded and custom bonded/external forces, NonbondedForce,
        CustomNonbondedForce (a CMMotionRemover is dropped); others raise TypeError. Every particle
        needs a mass > 0.
    topology : openmm.app.Topology
        One atom per particle of ``system``.
    positions : Quantity or array_like, shape (n, 3)
        nm; the molecule whole (not split across a periodic boundary).
    sigma, epsilon : Quantity, float or array_like, or None
        LJ σ (nm) and ε (kJ/mol) for mixing with the solvent, one value or one per particle.
        Default None: those of the System's NonbondedForce (then it must have one).
    files : (str, str) or None
        The files it was read from (System XML, PDB), which its TOML form names; set by :meth:`from_files`.

    Example
    -------
    >>> import openmm
    >>> from openmm import app
    >>> system = openmm.System(); _ = system.addParticle(39.948)
    >>> topology = app.Topology(); residue = topology.addResidue("AR", topology.addChain())
    >>> _ = topology.addAtom("Ar", app.Element.getBySymbol("Ar"), residue)
    >>> Solute(system, topology, [[0.0, 0.0, 0.0]], sigma=0.34, epsilon=0.998).n_particles
    1
    """

    def __init__(self, system, topology, positions, sigma=None, epsilon=None, files=None):
        if not isinstance(system, openmm.System):
            raise TypeError(f"system: expected an openmm.System, got {type(system).__name__}")
        if not isinstance(topology, app.Topology):
            raise TypeError(f"topology: expected an openmm.app.Topology, got {type(topology).__name__}")
        n = system.getNumParticles()
        if n < 1:
            raise ValueError("system: the solute's System has no particles")
        if topology.getNumAtoms() != n:
            raise ValueError(f"topology: {topology.getNumAtoms()} atoms for a System of {n} particles")
        positions = np.asarray(to_md_array(positions, unit.nanometer, "positions"), dtype=float)
        if positions.shape != (n, 3) or not np.all(np.isfinite(positions)):
            raise ValueError(f"positions: need {n} finite positions (n × 3, nm), got shape {positions.shape}")
        masses = np.array([system.getParticleMass(i).value_in_unit(unit.amu) for i in range(n)])
        if np.any(masses <= 0):
            raise ValueError("system: every solute particle needs a mass > 0 (no virtual sites or fixed particles)")
        _force_kinds(system)
        self.system, self.topology, self.positions, self.masses = system, topology, positions, masses
        self.sigma, self.epsilon = _lj_parameters(system, sigma, epsilon, n)
        self.declared_lj = sigma is not None
        self.files = None if files is None else tuple(os.path.abspath(os.fspath(f)) for f in files)

    @property
    def n_particles(self):
        return self.system.getNumParticles()

    @classmethod
    def from_files(cls, system, positions, sigma=None, epsilon=None):
        """A solute from a serialized System (``system``, XML) and a PDB or PDBx/mmCIF file (``positions``,
        topology and positions); a missing or unreadable file raises ValueError naming its parameter."""
        for name, path in (("system", system), ("positions", positions)):
            if not isinstance(path, (str, os.PathLike)) or not os.path.isfile(path):
                raise ValueError(f"{name}: no such file {path!r}")
        try:
            with open(system) as stream:
                loaded = openmm.XmlSerializer.deserialize(stream.read())
        except Exception as error:  # OpenMM raises a bare Exception for malformed XML
            raise ValueError(f"system: {system} is not a serialized openmm.System ({error})") from None
        if not isinstance(loaded, openmm.System):
            raise ValueError(f"system: {system} holds a {type(loaded).__name__}, not an openmm.System")
        reader = app.PDBxFile if os.fspath(positions).lower().endswith((".cif", ".pdbx")) else app.PDBFile
        try:
            structure = reader(os.fspath(positions))
        except Exception as error:
            raise ValueError(f"positions: {positions} is not a readable {reader.__name__[:-4]} file ({error})") from None
        return cls(loaded, structure.topology, structure.getPositions(asNumpy=True), sigma, epsilon,
                   files=(system, positions))

    def write(self, system, positions):
        """Write the System (XML) and a PDB to the paths ``system`` and ``positions``; returns the solute
        read back from them (which a scene's TOML form can name)."""
        with open(system, "w") as stream:
            stream.write(openmm.XmlSerializer.serialize(self.system))
        with open(positions, "w") as stream:
            app.PDBFile.writeFile(self.topology, self.positions * unit.nanometer, stream, keepIds=True)
        return Solute.from_files(system, positions, *((self.sigma, self.epsilon) if self.declared_lj else (None, None)))

    # Placement -------------------------------------------------------------------------------

    def centered_positions(self):
        """Positions relative to the centre of mass, nm (n × 3)."""
        return self.positions - self.masses @ self.positions / self.masses.sum()

    def placed_positions(self, geometry, box_lengths):
        """Positions with the centre of mass at the placed ``geometry``'s centre (a slab: x, and the
        middle of the box in y and z), nm."""
        center = np.asarray(geometry.center, dtype=float)
        if center.size == 1:
            center = np.array([float(center), 0.5 * box_lengths[1], 0.5 * box_lengths[2]])
        return self.centered_positions() + center

    def check_fits(self, geometry, box_lengths):
        """ValueError naming ``geometry`` unless every solute particle, placed, lies inside the region's
        atomistic core (distance from the centre < its inner distance)."""
        relative = self.centered_positions()
        # The distance from the centre as the geometry measures it (|x| for a slab, r for a sphere).
        reach = float(np.max(geometry.distance(self.placed_positions(geometry, box_lengths), box_lengths)))
        extent = float(np.max(np.abs(minimum_image(relative, np.asarray(box_lengths)))))
        if not reach < geometry.inner_distance or extent >= 0.5 * min(box_lengths):
            raise ValueError(f"geometry: the solute reaches {reach:.3f} nm from the region's centre, beyond its "
                             f"atomistic core ({geometry.inner_distance:.3f} nm); enlarge the region or bring a "
                             "smaller solute")

    # TOML ------------------------------------------------------------------------------------

    def to_dict(self):
        """The ``[solute]`` table: the files it was read from and the declared σ, ε."""
        if self.files is None:
            raise ValueError("solute: a solute built in memory names no files; write them first with "
                             "Solute.write(system_path, pdb_path)")
        data = {"system": self.files[0], "positions": self.files[1]}
        if self.declared_lj:  # one value where every particle has it
            for key, values in (("sigma_nm", self.sigma), ("epsilon_kJ_per_mol", self.epsilon)):
                data[key] = float(values[0]) if np.all(values == values[0]) else values.tolist()
        return data

    @classmethod
    def from_dict(cls, data, base_directory=None):
        """A solute from its ``[solute]`` table; relative paths start from ``base_directory``."""
        data = dict(data)
        allowed = ["system", "positions", "sigma_nm", "epsilon_kJ_per_mol"]
        unknown = sorted(set(data) - set(allowed))
        if unknown:
            raise ValueError(f"solute: unknown keys {unknown}; allowed: {allowed}")
        paths = []
        for key in ("system", "positions"):
            path = data.get(key)
            if not isinstance(path, str):
                raise ValueError(f"solute.{key}: must be a file path string, got {path!r}")
            paths.append(path if os.path.isabs(path) or base_directory is None else os.path.join(base_directory, path))
        return cls.from_files(*paths, sigma=data.get("sigma_nm"), epsilon=data.get("epsilon_kJ_per_mol"))

    def __eq__(self, other):
        return (isinstance(other, Solute) and self.files is not None and self.files == other.files
                and np.array_equal(self.sigma, other.sigma)
                and np.array_equal(self.epsilon, other.epsilon))

    def __repr__(self):
        where = f"from {self.files[0]}" if self.files else "in memory"
        return f"Solute({self.n_particles} particles, {where})"

