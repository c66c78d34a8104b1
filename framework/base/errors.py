"""The one exception type users see: a clear, one-line message naming the problem."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class TripodError(Exception):
    """A problem with the user's input or a request that cannot be met.

    The CLI prints ``str(err)`` on one line and exits non-zero, without a traceback.
    """


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the closest known name, or '' when nothing is close."""
    close = difflib.get_close_matches(str(name), list(known), n=1, cutoff=0.5)
    return f" (did you mean '{close[0]}'?)" if close else ""
