"""Wall-clock timing of one callable: warm-up, timeit-style autorange, median of repeats.

The callable is run through :class:`timeit.Timer` with its arguments bound as
globals of the timed statement, so no lambda or wrapper call is added to what
is measured; for microsecond functions (generated C called from Python) a
wrapper would be a visible share of the result.
"""

from __future__ import annotations

import statistics
import timeit
from dataclasses import dataclass

from ..errors import ArgumentError

__all__ = ["Timing", "TimingOptions", "measure"]


@dataclass(frozen=True)
class TimingOptions:
    """How hard to time each case.

    Attributes
    ----------
    repeat : int
        Timed repetitions; the reported time per call is their median.
    min_time : float
        Seconds each repetition should last at least; the number of calls in a
        repetition is the smallest of 1, 2, 5, 10, 20, 50, ... reaching it
        (as ``timeit`` does), found during the warm-up.
    """

    repeat: int = 5
    min_time: float = 0.1

    def __post_init__(self):
        if isinstance(self.repeat, bool) or not isinstance(self.repeat, int) or self.repeat < 1:
            raise ArgumentError(f"repeat: expected a positive integer, got {self.repeat!r}")
        if not isinstance(self.min_time, (int, float)) or not self.min_time > 0:
            raise ArgumentError(f"min_time: expected a positive number of seconds, got {self.min_time!r}")


@dataclass(frozen=True)
class Timing:
    """The result of timing one callable.

    Attributes
    ----------
    per_call : float
        Median over the repetitions of seconds per call.
    best : float
        Fastest repetition, seconds per call (the least disturbed by the
        other processes on a shared machine).
    calls : int
        Calls timed in all repetitions (warm-up excluded).
    total : float
        Seconds spent in those calls.
    """

    per_call: float
    best: float
    calls: int
    total: float

    def to_dict(self) -> dict:
        return {"per_call": self.per_call, "best": self.best, "calls": self.calls, "total": self.total}


def _autorange(timer: timeit.Timer, min_time: float) -> int:
    """Smallest ``number`` of the 1-2-5 sequence whose run lasts ``min_time``; runs as warm-up."""
    i = 1
    while True:
        for j in (1, 2, 5):
            number = i * j
            if timer.timeit(number) >= min_time:
                return number
        i *= 10


def measure(function, *args, options: TimingOptions | None = None) -> Timing:
    """Time ``function(*args)``.

    Parameters
    ----------
    function : callable
    *args
        Passed positionally on every call, unchanged.
    options : TimingOptions, optional

    Returns
    -------
    Timing
    """
    options = options or TimingOptions()
    names = [f"a{k}" for k in range(len(args))]
    namespace = {"f": function, **dict(zip(names, args, strict=True))}
    timer = timeit.Timer(f"f({', '.join(names)})", globals=namespace)
    number = _autorange(timer, options.min_time)
    runs = timer.repeat(repeat=options.repeat, number=number)
    per_call = [t / number for t in runs]
    return Timing(
        per_call=statistics.median(per_call),
        best=min(per_call),
        calls=number * options.repeat,
        total=sum(runs),
    )
