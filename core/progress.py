"""The one progress/cancel contract shared by every long job in ``core``.

A long function takes ``progress(done, total) -> bool``. It is called now and
then with the work done so far; returning ``False`` asks the job to stop, and
the job then raises :class:`Cancelled`. The GUI worker, the CLI and the tests
all drive the same code through this hook.
"""

from __future__ import annotations

from collections.abc import Callable

ProgressCallback = Callable[[int, int], bool]


class Cancelled(Exception):
    """Raised by a core job whose progress callback returned False."""


def report(progress: ProgressCallback | None, done: int, total: int) -> None:
    """Call ``progress(done, total)`` and raise :class:`Cancelled` if it returns False."""
    if progress is not None and progress(int(done), int(total)) is False:
        raise Cancelled(f"cancelled at {done} of {total}")


def wrap_progress(
    progress: ProgressCallback | None, start: float, end: float
) -> ProgressCallback | None:
    """Map a phase's own ``(done, total)`` onto the fraction ``[start, end]`` of a whole job.

    The wrapped callback reports to ``progress`` in units of 1/1000 of the whole job.
    """
    if progress is None:
        return None

    def phase(done: int, total: int) -> bool:
        fraction = start + (end - start) * (done / total if total else 1.0)
        return progress(round(1000 * fraction), 1000) is not False

    return phase
