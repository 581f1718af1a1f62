"""The experiment's design read from the data (fibrenet.analysis.design)."""

import numpy as np
import pytest
import yaml

from fibrenet.analysis.design import (Superposition, hypothesised_name, single_and_double,
                                      superpositions)


def test_the_matrix_config_gives_the_papers_two_superpositions():
    """config/config.yaml's variants: the doubles 10/2 and 10/5, each the
    superposition of the l_p 10 single with the l_p 2 or l_p 5 one."""
    from pathlib import Path

    cfg = yaml.safe_load((Path(__file__).parents[2] / "config" / "config.yaml").read_text())
    names = sorted(cfg["variants"])
    ei = [cfg["variants"][v]["ei"] for v in names]
    assert superpositions(names, ei) == [
        Superposition("hypothesised_10_2", "double_10_2", ("single_lp10", "single_lp2")),
        Superposition("hypothesised_10_5", "double_10_5", ("single_lp10", "single_lp5"))]


def test_names_do_not_matter_only_ei():
    names = ["stiff", "soft", "mix", "reversed"]
    ei = [[5.0, 5.0], [1.0, 1.0], [5.0, 1.0], [1.0, 5.0]]
    assert single_and_double(names, ei) == (["stiff", "soft"], ["mix", "reversed"])
    assert superpositions(names, ei) == [
        Superposition("hypothesised_mix", "mix", ("stiff", "soft")),
        Superposition("hypothesised_reversed", "reversed", ("soft", "stiff"))]
    assert hypothesised_name("double_10_2") == "hypothesised_10_2"


def test_no_superposition_without_both_singles_or_with_three_stiffnesses():
    assert superpositions(["s", "d"], [[5.0, 5.0], [5.0, 1.0]]) == []
    three = [[5.0, 5.0, 5.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [5.0, 1.0, 2.0]]
    assert superpositions(["a", "b", "c", "d"], three) == []
    # a variant without EI is neither single nor double
    assert single_and_double(["a", "b"], [[np.nan, np.nan], [1.0, 1.0]]) == (["b"], [])
    with pytest.raises(ValueError, match="one row of EI"):
        superpositions(["a", "b"], [[1.0, 1.0]])
