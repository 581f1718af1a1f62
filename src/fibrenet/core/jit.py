"""Shared numba settings.

FASTMATH allows fused multiply-add ('contract'), reciprocals ('arcp') and
ignoring the sign of zero ('nsz').  It deliberately omits 'nnan'/'ninf' (the
kernels must still see and report non-finite values) and 're-association'
('reassoc'): numba optimises a parallel kernel loaded from its on-disk cache
differently from the same kernel compiled afresh, and with re-association
the two rounded differently (the first run of a cold cache and every later
run differed by 1e-4 in the positions after 100 network steps; without it
they agree bitwise, docs/decisions.md D21).  Re-association let reductions
vectorise: the network step costs 4% (links) to 9% (links and sterics)
more without it.  The compiled code is the same for every fibre and
thread, so results stay independent of the thread count.

Kernels compile with ``error_model="numpy"``: a division by zero gives
inf/nan (which the step's status codes and divergence checks report as
`fibrenet.FibreBlowUp`) instead of raising inside a parallel region, where
numba can only surface it as an opaque ``SystemError``.
"""

FASTMATH = {"contract", "nsz", "arcp"}
