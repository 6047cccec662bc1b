"""Reporters for openmm.app.Simulation: profiles of density, temperature and mean w in the geometry's coordinate."""

import warnings

import numpy as np
from openmm import unit

from openmm_mpc._units import BOLTZMANN


def _center_vector(geometry):
    """The centre of a geometry as a 3-vector (nm); a slab's is its x."""
    center = geometry.center
    return np.asarray(center, dtype=float) if isinstance(center, tuple) else np.array([center, 0.0, 0.0])


class PeriodicReporter:
    """Base of the package's reporters: a report every ``report_interval`` steps from ``start_step`` on."""

    include = ("positions", "velocities")

    def describeNextReport(self, simulation):
        steps = self.report_interval - simulation.currentStep % self.report_interval
        return {"steps": steps, "periodic": False, "include": list(self.include)}

    def sampling(self, simulation):
        """Whether this report is a sample (not before ``start_step``)."""
        return simulation.currentStep >= self.start_step


class ProfileReporter(PeriodicReporter):
    """Accumulates density, temperature and mean-w profiles, one sample per report, binned in the
    scene geometry's own coordinate: x for a slab (bins of equal width over [0, L_x)), the distance
    r from the centre for a sphere (shells of equal volume over [0, L_min/2]; the box corners
    beyond are in no bin). The number density of a bin is its count over its volume. Only the
    fluid is profiled: a solute's particles (``model.solute_indices``) are left out.

    The bins stay in the region's frame when the region moves or is resized during the run
    (:mod:`openmm_mpc.run.region`): each sample is binned about the region's centre at that
    moment, a slab's x shifted by how far its centre has moved since the reporter was made, so
    that the coordinate keeps meaning "where in the region" and the mean w follows the region.

    Parameters
    ----------
    model : CoupledModel
        Gives the box, the masses and the current per-particle w.
    report_interval : int
        MD steps between samples.
    n_bins : int or None
        Number of bins; default: the scene's ``profile_bin_count`` (about σ/2 wide along the coordinate).
    start_step : int
        Samples before this step are skipped (equilibration). Default 0.

    Examples
    --------
    >>> from openmm_mpc import CoupledModel, PeriodicBox, Scene, SphereGeometry
    >>> scene = Scene.default().replace(box=PeriodicBox(4.9, 4.9, 4.9), geometry=SphereGeometry(0.7, 0.9))
    >>> model = CoupledModel(scene)
    >>> simulation = model.create_simulation()
    >>> reporter = ProfileReporter(model, report_interval=10)
    >>> simulation.reporters.append(reporter)
    >>> simulation.step(100)
    >>> sorted(reporter.profiles())[:2]
    ['mean_weight', 'number_density_error']

    Notes
    -----
    The temperature of a bin is Σ m v² / (3 k_B N_bin) with the velocities the integrator holds
    (leapfrog: half-step velocities, which are what the collisions act on).
    """

    def __init__(self, model, report_interval, n_bins=None, start_step=0):
        if report_interval < 1:
            raise ValueError(f"report_interval: must be a positive integer, got {report_interval}")
        self.model = model
        self.report_interval = int(report_interval)
        self.start_step = int(start_step)
        scene = model.scene
        self.geometry = scene.geometry
        self.box_lengths = scene.box.lengths
        self.n_bins = int(n_bins or scene.profile_bin_count)
        self.edges = self.geometry.profile_edges(self.box_lengths, self.n_bins)
        #: Volume of each bin (all are equal), nm³.
        self.bin_volume = self.geometry.bin_volume(self.box_lengths, self.n_bins)
        solute = np.asarray(getattr(model, "solute_indices", ()), dtype=np.int64)
        #: The particles profiled (all but a solute's), or a slice of all of them.
        self.fluid = np.setdiff1d(np.arange(len(model.masses)), solute) if solute.size else slice(None)
        self.counts = []
        self.twice_kinetic = []
        self.weight_sums = []

    def report(self, simulation, state):
        if not self.sampling(simulation):
            return
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        weights = self.model.current_weights(positions)[self.fluid]
        positions, velocities, masses = positions[self.fluid], velocities[self.fluid], self.model.masses[self.fluid]
        # Index n_bins: outside every bin (a sphere's box corners); dropped below.
        bins = self.geometry.profile_bins(self.in_region_frame(positions), self.box_lengths, self.n_bins)
        n = self.n_bins
        self.counts.append(np.bincount(bins, minlength=n + 1)[:n])
        self.twice_kinetic.append(np.bincount(bins, weights=masses * np.sum(velocities**2, axis=1),
                                              minlength=n + 1)[:n])
        self.weight_sums.append(np.bincount(bins, weights=weights, minlength=n + 1)[:n])

    def in_region_frame(self, positions):
        """``positions`` (N×3, nm) moved by the offset of the region's centre now from where it was
        when the reporter was made, so that binning them with that first geometry bins them about
        the region's current centre."""
        now = self.model.scene.geometry
        if now.center == self.geometry.center:
            return positions
        offset = _center_vector(now) - _center_vector(self.geometry)
        return positions - offset

    @property
    def n_samples(self):
        return len(self.counts)

    @property
    def bin_centers(self):
        """Bin centres in the geometry's coordinate (mid-points of the edges), nm."""
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    def profiles(self, n_blocks=None):
        """Mean profiles and their standard errors.

        Parameters
        ----------
        n_blocks : int or None
            None (default): errors over samples, taken as independent (a lower bound when samples
            are closer than the density's correlation time). An integer >= 2: the standard error of
            the means of that many consecutive blocks of samples (the honest one when each block
            is much longer than the correlation time; leftover samples at the end are not in a
            block but are in the means).

        Returns
        -------
        dict with NumPy arrays: ``x_nm`` (a slab) or ``r_nm`` (a sphere), ``number_density_nm3``, ``number_density_error``,
        ``temperature_K``, ``temperature_error``, ``mean_weight``.
        """
        if not self.counts:
            raise RuntimeError("ProfileReporter: no samples yet; run the simulation past start_step first")
        if n_blocks is not None and (isinstance(n_blocks, bool) or not isinstance(n_blocks, int)
                                     or not 2 <= n_blocks <= len(self.counts)):
            raise ValueError(f"n_blocks: must be an integer in [2, {len(self.counts)}] (the number of samples), "
                             f"got {n_blocks!r}")
        counts = np.array(self.counts, dtype=float)
        kinetic = np.array(self.twice_kinetic)
        weights = np.array(self.weight_sums)
        samples = counts.shape[0]
        density = counts / self.bin_volume
        with np.errstate(invalid="ignore", divide="ignore"):
            temperature = kinetic.sum(0) / (3.0 * BOLTZMANN * counts.sum(0))
            per_sample_temperature = kinetic / (3.0 * BOLTZMANN * counts)
            mean_weight = weights.sum(0) / counts.sum(0)
        def spread(values):
            if samples < 2:
                return np.full(self.n_bins, np.nan)
            with warnings.catch_warnings():  # a bin empty in all but one sample has no spread: NaN
                warnings.simplefilter("ignore", RuntimeWarning)
                return np.nanstd(values, axis=0, ddof=1) / np.sqrt(np.sum(np.isfinite(values), axis=0))
        if n_blocks is not None:
            length = samples // n_blocks
            block_counts = counts[:length * n_blocks].reshape(n_blocks, length, -1).sum(1)
            block_kinetic = kinetic[:length * n_blocks].reshape(n_blocks, length, -1).sum(1)
            with np.errstate(invalid="ignore", divide="ignore"):
                block_temperature = block_kinetic / (3.0 * BOLTZMANN * block_counts)
            density_error = (block_counts / (length * self.bin_volume)).std(0, ddof=1) / np.sqrt(n_blocks)
            temperature_error = spread(block_temperature)
        else:
            density_error, temperature_error = spread(density), spread(per_sample_temperature)
        return {f"{self.geometry.coordinate_name}_nm": self.bin_centers, "number_density_nm3": density.mean(0), "number_density_error": density_error,
                "temperature_K": temperature, "temperature_error": temperature_error, "mean_weight": mean_weight}
