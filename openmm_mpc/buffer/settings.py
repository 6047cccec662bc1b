"""The options of the buffer-force iteration, checked once (:class:`IterationSettings`), and the
profile's bin width."""

import dataclasses

from openmm import unit

from openmm_mpc._units import require_positive, to_md


@dataclasses.dataclass(frozen=True)
class IterationSettings:
    """The iteration's gains and shapes, checked here once, in MD units (nm, nm³ mol/kJ).

    Fields, units and defaults are those of :class:`ThermodynamicForceIteration`, which builds one;
    ``openmm-mpc equilibrate`` builds one too, to refuse a bad option before it builds a model.
    Quantities are converted; ``compressibility`` None stays None (the iteration takes the ideal
    gas's, which depends on the scene).

    Examples
    --------
    >>> IterationSettings(relaxation=0.3).relaxation
    0.3
    """

    compressibility: object = None
    relaxation: float = 0.5
    smoothing: object = 0.2
    tolerance: float = 0.02
    edge_taper: object = 0.2
    backtrack_factor: float = 1.5
    long_wavelength_compressibility: object = None
    long_wavelength: object = 0.3
    taper: str = "force"
    atomistic_density_correction: bool = False

    def __post_init__(self):
        per_pressure = unit.nanometer**3 * unit.mole / unit.kilojoule
        for name in ("compressibility", "long_wavelength_compressibility"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, require_positive(to_md(value, per_pressure, name), name,
                                                                " nm^3 mol/kJ"))
        for name in ("smoothing", "long_wavelength"):
            object.__setattr__(self, name, require_positive(to_md(getattr(self, name), unit.nanometer, name), name,
                                                            " nm"))
        if not 0.0 < self.relaxation <= 1.0:
            raise ValueError(f"relaxation: must be in (0, 1], got {self.relaxation}")
        if not self.tolerance > 0:
            raise ValueError(f"tolerance: must be > 0, got {self.tolerance}")
        if not self.backtrack_factor > 1.0:
            raise ValueError(f"backtrack_factor: must be > 1, got {self.backtrack_factor}")
        edge_taper = to_md(self.edge_taper, unit.nanometer, "edge_taper")
        if not edge_taper >= 0:
            raise ValueError(f"edge_taper: must be >= 0 nm, got {edge_taper}")
        if self.taper not in ("force", "potential"):
            raise ValueError(f"taper: must be 'force' or 'potential', got {self.taper!r}")
        if self.taper == "potential" and edge_taper == 0:
            raise ValueError("edge_taper: must be > 0 nm with taper='potential' (a potential step at the buffer "
                             "edge is an infinite force)")
        if not isinstance(self.atomistic_density_correction, bool):
            raise TypeError(f"atomistic_density_correction: must be True or False, got "
                            f"{self.atomistic_density_correction!r}")
        object.__setattr__(self, "relaxation", float(self.relaxation))
        object.__setattr__(self, "tolerance", float(self.tolerance))
        object.__setattr__(self, "backtrack_factor", float(self.backtrack_factor))
        object.__setattr__(self, "edge_taper", float(edge_taper))


def profile_bin_width(bin_width):
    """``bin_width`` in nm, checked (> 0), or None for the scene's own bins."""
    return None if bin_width is None else require_positive(to_md(bin_width, unit.nanometer, "bin_width"),
                                                           "bin_width", " nm")
