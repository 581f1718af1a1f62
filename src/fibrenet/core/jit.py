"""Shared numba settings.

FASTMATH allows re-association and fused multiply-add, so reductions in the
small dense kernels vectorise.  It deliberately omits 'nnan'/'ninf' (the
kernels must still see and report non-finite values).  The compiled code
is the same for every fibre and thread, so results stay independent of the
thread count.

Kernels compile with ``error_model="numpy"``: a division by zero gives
inf/nan (which the step's status codes and divergence checks report as
`fibrenet.FibreBlowUp`) instead of raising inside a parallel region, where
numba can only surface it as an opaque ``SystemError``.
"""

FASTMATH = {"reassoc", "contract", "nsz", "arcp"}
