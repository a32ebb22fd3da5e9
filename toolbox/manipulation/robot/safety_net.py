"""A wall-clock safety net around a Drake solve: iteration limits bound every solve, and
this only reports (``SafetyNetFired``) the rare solve that outlasts its time limit, whose result
would then depend on the machine's load."""

from __future__ import annotations

import contextlib
import time


class SafetyNetFired(Exception):
    """A solve outlasted its wall-clock safety net (its result would depend on load)."""


@contextlib.contextmanager
def safety_net(prog, seconds: float):
    """Abort ``prog``'s solve once it has run ``seconds`` (raises :class:`SafetyNetFired`).

    SNOPT 7.4 in Drake's wheel ignores its "Time limit" option (measured: a 0.05 s limit did
    not stop a 0.5 s solve), so the net is a visualization callback, which SNOPT calls at every
    evaluation of the costs and constraints; an exception there ends the solve.
    """
    deadline = time.perf_counter() + seconds
    message = (f"wall-clock safety net fired after {seconds:g} s "
               "(the result would depend on the machine's load)")

    def check(_values) -> None:
        if time.perf_counter() > deadline:
            raise SafetyNetFired(message)

    binding = prog.AddVisualizationCallback(check, prog.decision_variables())
    try:
        yield
    except RuntimeError as error:  # how an exception inside the solve comes back
        if message in str(error):
            raise SafetyNetFired(message) from None
        raise
    finally:
        prog.RemoveVisualizationCallback(binding)


