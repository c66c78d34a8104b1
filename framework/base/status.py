"""Status codes of a refiner's result (a code and, separately, a human-readable message)."""

from __future__ import annotations

from enum import StrEnum


class Status(StrEnum):
    """What a refiner did with its input.

    - ``ok``: the result is the refiner's own, safe and no worse than the input;
    - ``not_improved``: the refiner ran but the input was at least as good; it is returned;
    - ``gave_up``: nothing to work on or no safe result; the input is returned unchanged;
    - ``input_unsafe``: the input is not segment-safe (or does not join C0 and CK); returned;
    - ``solver_failed``: a numerical solver did not converge; the input is returned.
    """

    ok = "ok"
    gave_up = "gave_up"
    input_unsafe = "input_unsafe"
    solver_failed = "solver_failed"
    not_improved = "not_improved"

    @property
    def success(self) -> bool:
        """True when the returned trajectory is the refiner's answer (``ok`` or ``not_improved``)."""
        return self in (Status.ok, Status.not_improved)


__all__ = ["Status"]
