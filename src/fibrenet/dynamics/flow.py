"""Background flows: simple shear, steady or oscillatory (docs/model.md section 7).

The flow is ``u0 = g'(t) * y e_x`` (flow x, gradient y) in the solver's own
frame; other directions are a relabelling of the network (see
``fibrenet.runs.shear``).  Each time step uses the exact strain increment
``(g(t + dt) - g(t)) / dt`` as its shear rate, so affine motion of a point is
exact and the Lees-Edwards shift stays consistent with the fibres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["SteadyShear", "OscillatoryShear", "NoFlow"]


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


@dataclass(frozen=True)
class NoFlow:
    """Quiescent fluid."""

    def strain(self, t: float) -> float:
        return 0.0

    def strain_rate(self, t: float) -> float:
        return 0.0

    @property
    def period(self) -> float | None:
        return None

    def attrs(self) -> dict:
        return {"flow": "none"}


@dataclass(frozen=True)
class SteadyShear:
    """Steady simple shear ``g(t) = rate * t``."""

    rate: float

    def __post_init__(self):
        _finite("rate", self.rate)

    def strain(self, t: float) -> float:
        return self.rate * t

    def strain_rate(self, t: float) -> float:
        return self.rate

    @property
    def period(self) -> float | None:
        return None

    def attrs(self) -> dict:
        return {"flow": "steady_shear", "shear_rate": float(self.rate)}


@dataclass(frozen=True)
class OscillatoryShear:
    """Oscillatory simple shear ``g(t) = amplitude * sin(2 pi frequency t)``."""

    amplitude: float
    frequency: float = 1.0

    def __post_init__(self):
        if not _finite("amplitude", self.amplitude) > 0:
            raise ValueError(f"amplitude must be > 0, got {self.amplitude!r}")
        if not _finite("frequency", self.frequency) > 0:
            raise ValueError(f"frequency must be > 0, got {self.frequency!r}")

    def strain(self, t: float) -> float:
        return self.amplitude * math.sin(2.0 * math.pi * self.frequency * t)

    def strain_rate(self, t: float) -> float:
        w = 2.0 * math.pi * self.frequency
        return self.amplitude * w * math.cos(w * t)

    @property
    def period(self) -> float | None:
        return 1.0 / self.frequency

    def attrs(self) -> dict:
        return {"flow": "oscillatory_shear", "amplitude": float(self.amplitude),
                "frequency": float(self.frequency)}
