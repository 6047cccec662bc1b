"""Progress of the long commands: how far, how long so far and how long left, on standard error.

A :class:`Progress` prints one ``openmm-mpc: <label> k/n …, elapsed …, ~… left`` line per
update, at most every ``min_interval`` seconds (the last update always). It is quiet when
standard error is not a terminal, or everywhere after :func:`set_quiet` (the ``--quiet`` flag).

Examples
--------
>>> progress = Progress(3, "frames", enabled=False)
>>> for _ in range(3):
...     progress.advance()
>>> progress.done
3
"""

import sys
import time

_QUIET = False


def set_quiet(quiet):
    """Silence (True) or allow (False) every progress line of this process."""
    global _QUIET
    _QUIET = bool(quiet)


def shown_by_default():
    """Whether progress lines are printed: not quiet and standard error is a terminal."""
    return not _QUIET and bool(getattr(sys.stderr, "isatty", lambda: False)())


def duration_text(seconds):
    """``seconds`` as ``12s``, ``3m05s`` or ``2h07m`` (whole seconds: no float noise)."""
    seconds = max(0, int(round(seconds)))
    if seconds < 60:
        return f"{seconds}s"
    if seconds < 3600:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds // 3600}h{seconds // 60 % 60:02d}m"


class Progress:
    """Counts work done out of ``total`` and prints the time left.

    Parameters
    ----------
    total : int
        Units of work in all (>= 1).
    label : str
        What is counted, e.g. ``"iterations"``.
    enabled : bool or None
        Print lines (None, default: :func:`shown_by_default`).
    min_interval : float
        Fewest seconds between two lines (default 5).
    clock : callable
        Seconds, monotonic (default ``time.perf_counter``; tests pass their own).
    """

    def __init__(self, total, label, enabled=None, min_interval=5.0, clock=time.perf_counter):
        self.total = max(1, int(total))
        self.label = label
        self.enabled = shown_by_default() if enabled is None else enabled
        self.min_interval = min_interval
        self.clock = clock
        self.start = clock()
        self.last_shown = None
        self.done = 0

    def line(self, note=""):
        """The progress line for the work done so far."""
        elapsed = self.clock() - self.start
        text = f"{self.label} {self.done}/{self.total}"
        if note:
            text += f" ({note})"
        text += f", {duration_text(elapsed)} elapsed"
        if 0 < self.done < self.total:
            text += f", ~{duration_text(elapsed * (self.total - self.done) / self.done)} left"
        return text

    def advance(self, count=1, note=""):
        """Record ``count`` more units done and print a line when due."""
        self.done = min(self.total, self.done + count)
        now = self.clock()
        due = self.last_shown is None or now - self.last_shown >= self.min_interval or self.done == self.total
        if self.enabled and due:
            self.last_shown = now
            print(f"openmm-mpc: {self.line(note)}", file=sys.stderr, flush=True)


class StepProgress:
    """An OpenMM reporter that shows a :class:`Progress` of MD steps: ``simulation.reporters.append(
    StepProgress(total_steps, "profiles"))`` before a long ``simulation.step``.

    Parameters
    ----------
    total : int
        MD steps to come, counted from the simulation's step when the reporter first reports.
    label : str
        What runs, e.g. the script's name.
    interval : int
        MD steps between checks (default 100; lines still come at most every 5 s).
    enabled : bool or None
        As for :class:`Progress`.
    """

    def __init__(self, total, label, interval=100, enabled=None):
        self.progress = Progress(total, f"{label}: step", enabled=enabled)
        self.interval = max(1, int(interval))
        self.start_step = None

    def describeNextReport(self, simulation):  # noqa: N802 - OpenMM's reporter interface
        steps = self.interval - simulation.currentStep % self.interval
        return {"steps": steps, "periodic": None, "include": []}

    def report(self, simulation, state):
        if self.start_step is None:
            self.start_step = simulation.currentStep - self.interval
        self.progress.advance(simulation.currentStep - self.start_step - self.progress.done)
