"""Analysis of shear runs: rheology of a stress series, collection, variance, findings, frequency.

The rheology functions (``fibrenet.analysis.rheology``) are re-exported here,
so ``from fibrenet.analysis import fourier_coefficients`` works; the other
modules are imported by name (``fibrenet.analysis.collect`` ...).
"""

from . import rheology
from .rheology import *  # noqa: F401,F403

__all__ = list(rheology.__all__)
