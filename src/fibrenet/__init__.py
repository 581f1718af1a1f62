"""fibrenet: cross-linked semiflexible fibre networks in viscous shear flow.

Quick start::

    import numpy as np, fibrenet
    X = fibrenet.straight_fibres([[0, 0, 0]], [[1, 1, 0]], n_tangent=12)
    sim = fibrenet.Simulation(X, radius=0.008, bending_stiffness=6.557, dt=1e-3,
                              flow=fibrenet.OscillatoryShear(amplitude=1.0))
    ds = sim.advance(1.0)          # xarray.Dataset: time, strain, stress
"""

__version__ = "0.1.0"

import os as _os

if not ({"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(_os.environ)):
    # An explicit numba threading layer: GNU OpenMP, else numba's own
    # workqueue, never TBB.  With TBB installed (Debian's libtbb12, common on
    # clusters) numba's default picks it, and processes were seen to hang at
    # interpreter exit in tbb::finalize.  OpenMP is what numba picks when TBB
    # is absent, so this keeps the code paths every measurement in docs/ was
    # made on.  The layer does not change any result: every parallel kernel
    # writes disjoint per-fibre outputs in a fixed order.
    import numba as _numba

    _numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]

# compiled kernels are cached per source tree (`fibrenet._numba_cache`): first,
# before any kernel is defined
from . import _numba_cache  # noqa: E402

_numba_cache.install()

from .dynamics.flow import NoFlow, OscillatoryShear, SteadyShear  # noqa: E402
from .dynamics.hydrodynamics import Hydrodynamics  # noqa: E402
from .dynamics.simulation import (FibreBlowUp, Mobility, Simulation, Sterics,  # noqa: E402
                                  straight_fibres)

__all__ = ["Simulation", "Mobility", "straight_fibres", "SteadyShear", "OscillatoryShear",
           "NoFlow", "FibreBlowUp", "Sterics", "Hydrodynamics", "__version__"]
