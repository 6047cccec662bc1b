"""The run's own log: the progress lines as a CSV file in the output directory."""

import csv
import io
import os
import time


import openmm
from openmm import app, unit

from openmm_mpc.run.output import write_atomically

#: The columns of log.csv, units in the names (as openmm.app.StateDataReporter's CSV, in plain names).
COLUMNS = ("step", "time_ps", "temperature_K", "potential_energy_kJ_per_mol", "kinetic_energy_kJ_per_mol",
           "speed_ns_per_day")


class ProgressReporter(app.StateDataReporter):
    """openmm.app.StateDataReporter whose numbers are printed to 6 significant digits.

    The simulated time is a sum of time steps, so it carries rounding (49.99999999999862 ps after
    5000 steps of 0.01 ps); the progress lines are for reading, and log.csv holds the same values.
    """

    def _constructReportValues(self, simulation, state):
        values = super()._constructReportValues(simulation, state)
        return [float(f"{value:.6g}") if isinstance(value, float) else value for value in values]


class CSVLogReporter:
    """A Simulation reporter that appends one CSV row every ``interval`` steps, flushed at once.

    Parameters
    ----------
    path : str
        The CSV file. A new run (``start_step`` 0) replaces it; a resumed run keeps the rows up to
        ``start_step`` (a killed run may have logged past its checkpoint) and appends.
    interval : int
        MD steps between rows.
    start_step : int
        The step the run starts from (default 0).

    Notes
    -----
    The temperature is 2 E_kin / (n_dof k_B) with n_dof = 3 N − constraints − 3 when the system
    removes the centre-of-mass motion, as StateDataReporter computes it. The speed is that since
    the previous row (the first row: since the reporter was made), in ns of simulated time per day.
    A row holds the state after every reporter due at its step (the coupling driver's collision
    included) has run, as the checkpoint and the final state do.
    """

    def __init__(self, path, interval, start_step=0):
        self.interval = int(interval)
        kept = io.StringIO()
        csv.writer(kept).writerows([COLUMNS] + (_rows_up_to(path, start_step) if start_step else []))
        write_atomically(path, kept.getvalue())  # a kill now leaves the old log or the cut one
        self._stream = open(path, "a", newline="")
        self._writer = csv.writer(self._stream)
        self._dof = None
        self._last = (start_step, time.perf_counter())

    def describeNextReport(self, simulation):
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": None,
                "include": ["energy"]}

    def report(self, simulation, state):
        # A state of its own, not the one OpenMM took for this step's group of reports: that one
        # precedes the coupling driver's collision and identity update of this step.
        state = simulation.context.getState(getEnergy=True)
        if self._dof is None:
            system = simulation.system
            # The total momentum is held at zero by a CMMotionRemover, or by the streaming integrator.
            removes = any(isinstance(force, openmm.CMMotionRemover) for force in system.getForces()) or bool(
                getattr(simulation.integrator, "getMomentumRemoval", lambda: False)())
            self._dof = 3 * system.getNumParticles() - system.getNumConstraints() - 3 * removes
        kinetic = state.getKineticEnergy().value_in_unit(unit.kilojoule_per_mole)
        temperature = 2 * kinetic / (self._dof * unit.MOLAR_GAS_CONSTANT_R.value_in_unit(
            unit.kilojoule_per_mole / unit.kelvin))
        step, now = simulation.currentStep, time.perf_counter()
        elapsed_ps = (step - self._last[0]) * simulation.integrator.getStepSize().value_in_unit(unit.picosecond)
        speed = elapsed_ps * 1e-3 * 86400 / (now - self._last[1]) if now > self._last[1] else float("nan")
        self._last = (step, now)
        self._writer.writerow([step, f"{state.getTime().value_in_unit(unit.picosecond):.6g}", f"{temperature:.6g}",
                               f"{state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole):.10g}",
                               f"{kinetic:.10g}", f"{speed:.4g}"])
        self._stream.flush()

    def close(self):
        self._stream.close()


def _rows_up_to(path, step):
    """The data rows of the CSV log ``path`` up to ``step`` (none if the file is missing)."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as stream:
        rows = list(csv.reader(stream))[1:]
    return [row for row in rows if row and row[0].isdigit() and int(row[0]) <= step]
