"""Stopping a run cleanly on SIGINT or SIGTERM, at the next step boundary."""

import signal
import threading

#: The signals a run stops on, and the exit code of a process stopped by each (128 + signal number).
STOP_SIGNALS = {signal.SIGINT: 130, signal.SIGTERM: 143}


class RunInterrupted(Exception):
    """The run stopped on a signal after writing its summary, final state and checkpoint.

    Parameters
    ----------
    signum : int
        The signal (SIGINT or SIGTERM).
    resume_command : str
        The command line that continues the run.

    Attributes
    ----------
    exit_code : int
        130 for SIGINT, 143 for SIGTERM (the shell's 128 + signal number).
    """

    def __init__(self, signum, resume_command):
        self.signum = int(signum)
        self.resume_command = resume_command
        self.exit_code = STOP_SIGNALS.get(self.signum, 128 + self.signum)
        super().__init__(f"interrupted by {signal.Signals(self.signum).name}; resume with: {resume_command}")


class StopRequested(Exception):
    """Raised by :class:`SignalStop`'s reporter inside ``Simulation.step`` to end the stepping."""


class SignalStop:
    """A context manager that turns SIGINT and SIGTERM into a stop at the next step boundary.

    While active, a stop signal only records itself (``signum``); :attr:`reporter`, appended last
    to a Simulation's reporters, then asks for a report one step later and raises
    :class:`StopRequested` from it, after every reporter due at that step (the coupling driver
    included) has run, so the state it leaves is one a checkpoint can hold. The previous handlers
    are restored on exit. Outside the main thread (where Python allows no handlers) it does nothing.
    """

    def __init__(self):
        self.signum = None
        self._previous = {}
        self.reporter = _StopReporter(self)

    def _handle(self, signum, frame):
        self.signum = signum

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc):
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
        return False


class _StopReporter:
    """A Simulation reporter that is due in one step once a stop was requested, and then raises."""

    def __init__(self, stop):
        self.stop = stop

    def describeNextReport(self, simulation):
        # Positions, unwrapped: OpenMM generates the unwrapped group of reports last, and this
        # reporter is last in it; no state is taken until a stop was requested.
        steps = 1 if self.stop.signum is not None else 2**62
        return {"steps": steps, "periodic": False, "include": ["positions"]}

    def report(self, simulation, state):
        raise StopRequested(self.stop.signum)
