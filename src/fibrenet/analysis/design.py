"""The experiment's design as the data record it: which variants are single and
double networks, and which superposition belongs to which double network.

Nothing here reads a variant's name for its meaning.  A *single* network has
the same bending stiffness EI in every subnetwork, a *double* network
different ones.  The paper's *hypothesised* network of a double network with
EI = (E_0, E_1) is half the sum of the stresses of the single networks with
EI = (E_0, E_0) and (E_1, E_1), on the same seed, direction and amplitude
(`fibrenet.analysis.analyse.hypothesised_double`); it exists when both
single networks were run.  Its name is the double network's with
``double_`` replaced by ``hypothesised_`` (``hypothesised_`` prefixed when
the name does not start with ``double_``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Superposition", "hypothesised_name", "measured_variants", "single_and_double",
           "superpositions"]


@dataclass(frozen=True)
class Superposition:
    """The hypothesised network ``name`` of the double network ``double``:
    half the sum of the singles ``parts`` (the one with subnetwork 0's EI
    first)."""

    name: str
    double: str
    parts: tuple[str, str]


def hypothesised_name(double: str) -> str:
    """``double_10_2`` -> ``hypothesised_10_2``; ``dn`` -> ``hypothesised_dn``."""
    double = str(double)
    if double.startswith("double_"):
        return "hypothesised_" + double.removeprefix("double_")
    return "hypothesised_" + double


def _ei_rows(variants, ei) -> list[np.ndarray]:
    ei = np.asarray(ei, dtype=float)
    if ei.ndim != 2 or ei.shape[0] != len(variants):
        raise ValueError(f"ei: expected one row of EI per subnetwork for each of the "
                         f"{len(variants)} variants, got shape {ei.shape}")
    return list(ei)


def single_and_double(variants, ei) -> tuple[list[str], list[str]]:
    """The single and the double networks among ``variants`` (in their order),
    from ``ei`` (variants x subnetworks); a variant without a finite EI in
    every subnetwork is neither."""
    singles, doubles = [], []
    for v, row in zip(variants, _ei_rows(variants, ei)):
        if np.all(np.isfinite(row)):
            (singles if np.all(row == row[0]) else doubles).append(str(v))
    return singles, doubles


def superpositions(variants, ei) -> list[Superposition]:
    """The hypothesised network of every double network among ``variants``
    whose two single networks are among them too, in the order of the
    doubles.  A double network of more than two distinct EI values has
    none."""
    rows = dict(zip(map(str, variants), _ei_rows(variants, ei)))
    singles, doubles = single_and_double(variants, ei)
    by_ei = {}
    for s in singles:
        by_ei.setdefault(float(rows[s][0]), s)
    out = []
    for d in doubles:
        values = rows[d]
        first, other = float(values[0]), [float(x) for x in values if x != values[0]]
        if len(set(other)) != 1:
            continue
        a, b = by_ei.get(first), by_ei.get(other[0])
        if a is not None and b is not None:
            out.append(Superposition(hypothesised_name(d), d, (a, b)))
    return out


def measured_variants(ds) -> tuple[list[str], np.ndarray]:
    """Names and EI rows (variants x subnetworks) of the variants of a runs or
    analysis dataset that were run, i.e. not ``kind`` "hypothesised"; empty
    if the dataset has no ``ei``."""
    if ds is None or "ei" not in ds or "variant" not in ds.coords:
        return [], np.zeros((0, 0))
    names = [str(v) for v in ds.variant.values]
    kind = ds["kind"].values.astype(str) if "kind" in ds else np.full(len(names), "run")
    keep = [i for i, k in enumerate(kind) if k != "hypothesised"]
    return [names[i] for i in keep], ds["ei"].transpose("variant", ...).values[keep]
