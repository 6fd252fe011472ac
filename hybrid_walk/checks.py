"""Checks of parameter dataclasses, shared by the controller's parameter groups."""

from __future__ import annotations

import math
from collections.abc import Iterable


def require_nonnegative(params: object, prefix: str, names: Iterable[str]) -> None:
    """Raise ValueError naming ``prefix.name`` for the first of ``names`` not finite and >= 0."""
    for name in names:
        value = getattr(params, name)
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{prefix}.{name} must be finite and >= 0, got {value}")
