"""Link counts and coordination (fibrenet.networks.connectivity) on hand-counted graphs."""

import math

import numpy as np
import pytest

from fibrenet.networks.connectivity import connectivity


def test_counts_on_a_small_graph_with_a_repeated_link():
    # fibres 0,1 (label 0), 2,3 (label 1); links 0-1 twice, 1-2, 2-3
    links = [[0, 1], [1, 0], [1, 2], [3, 2]]
    c = connectivity(links, 4, groups=[0, 0, 1, 1])
    assert c["links_per_fibre"] == 1.0                      # 4 links / 4 fibres
    assert c["coordination"] == 1.5                         # degrees 1, 2, 2, 1
    assert c["links_per_fibre_g0"] == 1.0                   # 2 links inside / 2 fibres
    assert c["links_per_fibre_g1"] == 0.5
    assert c["coordination_g0"] == 1.5 and c["coordination_g1"] == 1.5
    assert c["links_between_per_fibre"] == 0.25


def test_no_links_no_groups_and_bad_input():
    c = connectivity(np.zeros((0, 2)), 3)
    assert c["links_per_fibre"] == 0.0 and c["coordination"] == 0.0
    assert c["links_per_fibre_g0"] == 0.0
    c = connectivity([[0, 1]], 3, groups=[0, 0, 2])
    assert math.isnan(c["coordination_g1"])
    with pytest.raises(ValueError, match="itself"):
        connectivity([[1, 1]], 3)
    with pytest.raises(ValueError, match="groups"):
        connectivity([[0, 1]], 3, groups=[0, 1])
