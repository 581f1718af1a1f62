"""fibrenet: cross-linked semiflexible fibre networks in viscous shear flow.

Quick start::

    import numpy as np, fibrenet
    X = fibrenet.straight_fibres([[0, 0, 0]], [[1, 1, 0]], n_tangent=12)
    sim = fibrenet.Simulation(X, radius=0.008, bending_stiffness=6.557, dt=1e-3,
                              flow=fibrenet.OscillatoryShear(amplitude=1.0))
    ds = sim.advance(1.0)          # xarray.Dataset: time, strain, stress
"""

__version__ = "0.1.0"

from .flow import NoFlow, OscillatoryShear, SteadyShear  # noqa: E402
from .simulation import FibreBlowUp, Mobility, Simulation, Sterics, straight_fibres  # noqa: E402

__all__ = ["Simulation", "Mobility", "straight_fibres", "SteadyShear", "OscillatoryShear",
           "NoFlow", "FibreBlowUp", "Sterics", "__version__"]
