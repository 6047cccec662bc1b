"""Analysis of mdtraj trajectories of a scene: density profile along x, mean-squared displacement."""

import numpy as np
from openmm import unit


def _box_lengths(trajectory, scene):
    if trajectory.unitcell_lengths is not None:
        return np.asarray(trajectory.unitcell_lengths, dtype=float)
    return np.tile(np.asarray(scene.box.lengths), (trajectory.n_frames, 1))


def density_profile(trajectory, scene, n_bins=None, atom_indices=None):
    """Number density along x averaged over the frames of ``trajectory``.

    Parameters
    ----------
    trajectory : mdtraj.Trajectory
    scene : Scene
        Gives the box (used when the trajectory has no unit cell) and the default binning.
    n_bins : int or None
        Bins along x; default: about σ/2 wide.
    atom_indices : array-like or None
        Particles to count; default all.

    Returns
    -------
    x : Quantity, nm
        Bin centres.
    density : Quantity, nm⁻³
    """
    n_bins = int(n_bins or scene.profile_bin_count)
    lengths = _box_lengths(trajectory, scene)
    xyz = trajectory.xyz if atom_indices is None else trajectory.xyz[:, atom_indices]
    fractional = np.mod(xyz[:, :, 0] / lengths[:, :1], 1.0)
    bins = np.minimum((fractional * n_bins).astype(np.int64), n_bins - 1)
    counts = np.bincount(bins.ravel(), minlength=n_bins) / trajectory.n_frames
    bin_volume = np.mean(lengths[:, 0] * lengths[:, 1] * lengths[:, 2]) / n_bins
    centers = (np.arange(n_bins) + 0.5) * np.mean(lengths[:, 0]) / n_bins
    return centers * unit.nanometer, counts / bin_volume * unit.nanometer**-3


def unwrap(trajectory, scene=None):
    """Continuous coordinates (nm): frame-to-frame displacements taken at minimum image.

    Valid when no particle moves more than half a box edge between frames.
    """
    lengths = _box_lengths(trajectory, scene)
    xyz = np.asarray(trajectory.xyz, dtype=float)
    steps = np.diff(xyz, axis=0)
    steps -= lengths[1:, None, :] * np.round(steps / lengths[1:, None, :])
    return np.concatenate([xyz[:1], xyz[:1] + np.cumsum(steps, axis=0)], axis=0)


def mean_squared_displacement(trajectory, scene=None, atom_indices=None, max_lag=None):
    """MSD(τ) = ⟨|r(t + τ) − r(t)|²⟩ over particles and all time origins.

    Parameters
    ----------
    trajectory : mdtraj.Trajectory
        Frames equally spaced in time.
    scene : Scene or None
        Gives the box if the trajectory has no unit cell.
    atom_indices : array-like or None
        Particles to average over; default all.
    max_lag : int or None
        Largest lag in frames; default n_frames − 1.

    Returns
    -------
    lag_time : Quantity, ps
    msd : Quantity, nm²
    """
    positions = unwrap(trajectory, scene)
    if atom_indices is not None:
        positions = positions[:, atom_indices]
    n_frames = positions.shape[0]
    max_lag = n_frames - 1 if max_lag is None else int(max_lag)
    if not 0 < max_lag < n_frames:
        raise ValueError(f"max_lag: must be in [1, {n_frames - 1}] frames, got {max_lag}")
    msd = np.array([np.mean(np.sum((positions[lag:] - positions[:-lag]) ** 2, axis=2)) for lag in range(1, max_lag + 1)])
    msd = np.concatenate([[0.0], msd])
    frame_time = float(trajectory.timestep) if n_frames > 1 else 0.0
    return np.arange(max_lag + 1) * frame_time * unit.picosecond, msd * unit.nanometer**2
