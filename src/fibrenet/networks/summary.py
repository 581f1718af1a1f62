"""One-paragraph description of a network file, for the workflow's logs.

``python -m fibrenet.networks.summary NETWORK.nc`` prints the fibre, link and
subnetwork counts, the links per fibre and the closest approach of two
fibres (node to node, minimum image), so that a log says what was built.
"""

from __future__ import annotations

import sys

import numpy as np

__all__ = ["describe_network"]


def describe_network(path) -> str:
    from .network import Network

    net = Network.load(path)
    per_fibre = np.bincount(np.asarray(net.link_fibres).ravel(), minlength=net.n_fibres)
    groups = np.bincount(np.asarray(net.groups), minlength=1)
    X = np.asarray(net.positions)
    pts = X.reshape(-1, 3)
    owner = np.repeat(np.arange(net.n_fibres), X.shape[1])
    closest = np.inf
    for i in range(net.n_fibres):  # a summary, not a kernel: O(n^2) nodes is fine here
        d = pts[owner > i] - X[i][:, None, :].reshape(-1, 1, 3)
        d -= net.box * np.round(d / net.box)
        if d.size:
            closest = min(closest, float(np.sqrt((d ** 2).sum(-1)).min()))
    return (f"{path}: {net.n_fibres} fibres (N = {net.n_tangent}, radius {net.radius:g}) in a "
            f"box of {net.box:g}; subnetworks {dict(enumerate(groups.tolist()))}; "
            f"{net.n_links} links, {per_fibre.min() if net.n_fibres else 0}-"
            f"{per_fibre.max() if net.n_fibres else 0} per fibre "
            f"({int((per_fibre == 0).sum())} fibres without one); closest approach of two "
            f"fibres' nodes {closest:.3g}")


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        print(describe_network(arg))
