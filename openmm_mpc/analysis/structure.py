"""Pair structure of a trajectory: the radial distribution function g(r) around chosen centre particles.

g(r) is measured between a set of *centre* particles, which may change from frame to frame (for
example those in the middle of the LJ slab), and *all* particles, at minimum-image distances in
a rectangular periodic box (SciPy's periodic k-d tree). It is normalised by the number density
of the other particles, so the neighbour count of a centre in a shell is n 4πr² g(r) dr.
"""

import dataclasses

import numpy as np
from openmm import unit
from scipy.spatial import cKDTree

from openmm_mpc._units import require_int, require_positive, to_md
from openmm_mpc.analysis.profiles import _box_lengths


@dataclasses.dataclass(frozen=True)
class RadialDistribution:
    """g(r) with its block-averaging error.

    Attributes
    ----------
    r : Quantity, nm
        Bin centres.
    edges : Quantity, nm
        Bin edges, ``n_bins + 1`` of them from 0 to r_max; bin k holds distances in (edges[k], edges[k+1]].
    g : numpy.ndarray
        g(r) per bin (dimensionless).
    error : numpy.ndarray
        Standard error of g per bin from ``n_blocks`` consecutive blocks of frames.
    number_density : float
        The density g is normalised by, nm⁻³: (N − 1)/V averaged over frames with each frame
        weighted by its number of centres.
    centers_per_frame : numpy.ndarray of int
        Number of centre particles in each frame.
    n_blocks : int
        Number of blocks behind ``error``.
    """

    r: object
    edges: object
    g: np.ndarray
    error: np.ndarray
    number_density: float
    centers_per_frame: np.ndarray
    n_blocks: int

    @property
    def shell_volumes(self):
        """Volume of each spherical shell, nm³."""
        edges = self.edges.value_in_unit(unit.nanometer)
        return 4.0 * np.pi / 3.0 * np.diff(edges**3)

    def running_coordination_number(self):
        """Mean number of neighbours of a centre within each upper bin edge: n ∫₀^r 4πr'² g(r') dr'.

        Returns
        -------
        numpy.ndarray
            One value per bin, at ``edges[1:]`` (exact sums over the shells, no quadrature error).
        """
        return self.number_density * np.cumsum(self.g * self.shell_volumes)


def slab_centers(geometry, half_width):
    """A centre selection for :func:`radial_distribution`: particles with |x − x_c| ≤ ``half_width``.

    Parameters
    ----------
    geometry : SlabGeometry
        Placed geometry (its ``center`` set, as in ``scene.geometry``); x_c is its centre.
    half_width : Quantity or float
        Half the thickness of the layer of centres, nm (> 0).

    Returns
    -------
    callable
        ``select(xyz, box_lengths)`` → boolean mask over particles, for one frame (nm).
    """
    if getattr(geometry, "center", None) is None:
        raise ValueError("geometry: needs a placed geometry with its centre set (use scene.geometry)")
    half_width = require_positive(to_md(half_width, unit.nanometer, "half_width"), "half_width", " nm")

    def select(xyz, box_lengths):
        return geometry.distance_from_center(xyz[:, 0], box_lengths[0]) <= half_width

    return select


def radial_distribution(trajectory, r_max, n_bins, centers=None, scene=None, n_blocks=5):
    """g(r) between centre particles and all particles, minimum image in a rectangular periodic box.

    For frame f with N particles in volume V_f and the set C_f of centres, the number of
    (centre, other particle) pairs at distance in bin k is counted; then

        g_k = Σ_f count_{f,k} / Σ_f [ |C_f| (N − 1)/V_f · V_shell,k ],

    so that uniformly random points give g = 1 in expectation. A centre's own position is not
    counted, every other particle (centre or not) is.

    Parameters
    ----------
    trajectory : mdtraj.Trajectory
        Positions in nm; its unit cell must be rectangular (all angles 90°). Coordinates need not
        be wrapped into the box.
    r_max : Quantity or float
        Largest distance, nm (> 0, at most half the smallest box edge of every frame, so that no
        particle is counted twice through a periodic image).
    n_bins : int
        Number of equal bins in [0, r_max] (>= 1).
    centers : None, callable or sequence
        Which particles are centres in each frame. None (default): all particles. A callable
        ``select(xyz, box_lengths)``, called once per frame with the frame's positions wrapped into
        the box (nm, shape (N, 3)) and box edges (nm, shape (3,)), returning a boolean mask or an
        index array (e.g. :func:`slab_centers`). A sequence with one boolean mask or index array
        per frame.
    scene : Scene or None
        Gives the box when the trajectory has no unit cell; default None.
    n_blocks : int
        Consecutive blocks of frames for the standard error (2 <= n_blocks <= n_frames); default 5.

    Returns
    -------
    RadialDistribution
        r and edges in nm, g, its standard error, the normalising density (nm⁻³) and the number
        of centres per frame.

    Notes
    -----
    When the centres are chosen by position (e.g. the middle of the LJ slab), the shell of radius
    r_max around a centre may reach beyond that region: neighbours there are counted as they are.
    For the coupled model this is intended, since particles in the buffer are neighbours of the
    slab's particles and the structure around those must be the atomistic one. Centres closer
    than r_max to a region with a different density make g(r) at large r differ from that of a
    homogeneous fluid.

    The block error treats blocks as independent: blocks must be longer than the time over which
    the local structure decorrelates.
    """
    r_max = require_positive(to_md(r_max, unit.nanometer, "r_max"), "r_max", " nm")
    n_bins = require_int(n_bins, "n_bins")
    n_frames = trajectory.n_frames
    n_blocks = require_int(n_blocks, "n_blocks", minimum=2)
    if n_blocks > n_frames:
        raise ValueError(f"n_blocks: must be at most the number of frames ({n_frames}), got {n_blocks}")
    if trajectory.unitcell_lengths is None and scene is None:
        raise ValueError("scene: the trajectory has no unit cell; pass the scene to give the box")
    angles = trajectory.unitcell_angles
    if trajectory.unitcell_lengths is not None and angles is not None and not np.allclose(angles, 90.0, atol=1e-3):
        raise ValueError("trajectory: the unit cell must be rectangular (all angles 90 degrees)")
    lengths = _box_lengths(trajectory, scene)
    if r_max > 0.5 * lengths.min() * (1 + 1e-9):
        raise ValueError(f"r_max: must be at most half the smallest box edge ({0.5 * lengths.min()} nm), "
                         f"got {r_max} nm")
    if centers is not None and not callable(centers) and len(centers) != n_frames:
        raise ValueError(f"centers: need one selection per frame ({n_frames}), got {len(centers)}")

    edges = np.linspace(0.0, r_max, n_bins + 1)
    n_atoms = trajectory.n_atoms
    counts = np.zeros((n_frames, n_bins))
    n_centers = np.zeros(n_frames, dtype=np.int64)
    other_density = np.empty(n_frames)
    for frame in range(n_frames):
        box = lengths[frame]
        wrapped = _wrap(np.asarray(trajectory.xyz[frame], dtype=float), box)
        selected = _center_indices(centers, frame, wrapped, box, n_atoms)
        n_centers[frame] = selected.size
        other_density[frame] = (n_atoms - 1) / np.prod(box)
        if selected.size == 0:
            continue
        everyone = cKDTree(wrapped, boxsize=box)
        cumulative = cKDTree(wrapped[selected], boxsize=box).count_neighbors(everyone, edges)
        counts[frame] = np.diff(cumulative)  # each centre's distance 0 to itself only enters edges[0] = 0

    if n_centers.sum() == 0:
        raise ValueError("centers: no particle was selected as a centre in any frame")
    shell_volumes = 4.0 * np.pi / 3.0 * np.diff(edges**3)
    expected_per_volume = n_centers * other_density  # Σ over frames gives the ideal-gas count per nm³ of shell

    blocks = np.array_split(np.arange(n_frames), n_blocks)
    block_norm = np.array([expected_per_volume[block].sum() for block in blocks])
    if np.any(block_norm == 0):
        raise ValueError(f"centers: a block of frames has no centre at all; use fewer than n_blocks = {n_blocks}")
    block_g = np.array([counts[block].sum(axis=0) for block in blocks]) / (block_norm[:, None] * shell_volumes)
    g = counts.sum(axis=0) / (expected_per_volume.sum() * shell_volumes)
    error = block_g.std(axis=0, ddof=1) / np.sqrt(n_blocks)
    number_density = float(expected_per_volume.sum() / n_centers.sum())
    return RadialDistribution(r=0.5 * (edges[1:] + edges[:-1]) * unit.nanometer, edges=edges * unit.nanometer, g=g,
                              error=error, number_density=number_density, centers_per_frame=n_centers,
                              n_blocks=n_blocks)


def _wrap(xyz, box):
    """Coordinates in [0, box) as the periodic k-d tree requires (x − L floor(x/L) can round to L)."""
    wrapped = xyz - box * np.floor(xyz / box)
    return np.where(wrapped >= box, 0.0, wrapped)


def _center_indices(centers, frame, wrapped, box, n_atoms):
    if centers is None:
        return np.arange(n_atoms)
    selection = centers(wrapped, box) if callable(centers) else centers[frame]
    selection = np.asarray(selection)
    if selection.dtype == bool:
        if selection.shape != (n_atoms,):
            raise ValueError(f"centers: a boolean mask must have one entry per particle ({n_atoms}), "
                             f"got shape {selection.shape} in frame {frame}")
        return np.flatnonzero(selection)
    if selection.size and (not np.issubdtype(selection.dtype, np.integer) or selection.ndim != 1
                           or selection.min() < 0 or selection.max() >= n_atoms):
        raise ValueError(f"centers: indices must be integers in [0, {n_atoms}), frame {frame}")
    return np.unique(selection.astype(np.int64))
