"""Analysis of shear runs: rheology of a stress series, the paper's signatures,
collection, the design, variance, findings, frequency.

The rheology and signature functions (``fibrenet.analysis.rheology``, with
``analyse_run`` and ``hypothesised_double`` of ``fibrenet.analysis.analyse``,
and ``fibrenet.analysis.signatures``) are re-exported here,
so ``from fibrenet.analysis import fourier_coefficients`` works; the other
modules are imported by name (``fibrenet.analysis.collect`` ...).
"""

from . import analyse, rheology, signatures
from .analyse import *  # noqa: F401,F403
from .rheology import *  # noqa: F401,F403
from .signatures import *  # noqa: F401,F403

__all__ = list(rheology.__all__) + list(analyse.__all__) + list(signatures.__all__)
