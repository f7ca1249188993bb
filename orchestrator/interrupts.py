"""Ctrl-C (SIGINT) and SIGTERM: stop cleanly, also while an FMU is stepping.

Python delivers a signal's exception in whatever Python code runs next; during an FMU call that is
the FMU's own Python code, which pythonfmu's wrapper turns into fmi2Fatal (the instance is lost and
the run reports an FMU failure instead of the interrupt). While a call into an FMU is under way
(``with fmu_call:``) the handlers only note the signal; its exception is raised as soon as the call
has returned. Outside FMU calls they raise at once, like Python's default SIGINT handler.

SIGINT raises ``KeyboardInterrupt``, SIGTERM raises ``Terminated``; both unwind through ``finally``
blocks, so FMU instances are terminated, temporary files and FMU extractions removed, and no result
file is written half (``orchestrator/results.py`` writes through a temporary file).
"""
from __future__ import annotations

import signal
import threading


class Terminated(BaseException):
    """The process was asked to stop (SIGTERM)."""


_depth = 0
_pending: BaseException | None = None


def _exception(signum: int) -> BaseException:
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated()


def _handler(signum, frame) -> None:
    global _pending
    if _depth:
        _pending = _pending or _exception(signum)
    else:
        raise _exception(signum)


def install(sigterm: bool = False):
    """Install the deferring handlers (main thread only): for SIGINT when Python's default handler is
    in place, for SIGTERM too with ``sigterm`` (the command line asks for it; a library user's own
    SIGTERM handling is left alone). Returns a function that puts the previous handlers back."""
    previous = {}
    if threading.current_thread() is threading.main_thread():
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            previous[signal.SIGINT] = signal.signal(signal.SIGINT, _handler)
        if sigterm and signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
            previous[signal.SIGTERM] = signal.signal(signal.SIGTERM, _handler)

    def restore() -> None:
        for signum, handler in previous.items():
            signal.signal(signum, handler)

    return restore


class _FmuCall:
    """Context of one call into an FMU: a signal during it is raised after it."""

    def __enter__(self):
        global _depth
        _depth += 1

    def __exit__(self, exc_type, exc, tb):
        global _depth, _pending
        _depth -= 1
        if not _depth and _pending is not None:
            pending, _pending = _pending, None
            if exc_type is None:
                raise pending
        return False


fmu_call = _FmuCall()
