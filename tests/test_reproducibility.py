"""The same numbers from kernels compiled afresh and loaded from numba's cache."""

import os
import subprocess
import sys

import numpy as np

import fibrenet
from fibrenet.networks.random import random_network

RUN = """
import sys
import numpy as np
sys.path.insert(0, {tests!r})
from test_reproducibility import run
np.save(sys.argv[1], run())
"""


def run():
    """20 sheared BDF2 steps of a 12-fibre network with implicit links and
    implicit steric contacts (every kernel of the workflow's step)."""
    net = random_network(12, box=1.0, n_tangent=6, seed=3, link_cutoff=0.15)
    sim = fibrenet.Simulation(
        net.positions, radius=0.008, bending_stiffness=1.0, dt=1e-3, links=net.links,
        crosslink_stiffness=800.0, box=1.0, link_scheme="implicit", time_scheme="bdf2",
        flow=fibrenet.OscillatoryShear(1.0), sterics=fibrenet.Sterics(0.2, delta=0.02))
    for _ in range(20):
        sim.step()
    return sim.positions


def test_kernels_from_the_cache_give_the_bits_of_kernels_compiled_in_this_process(tmp_path):
    """This process's kernels against a new process that loads them from the
    same on-disk cache: bitwise the same positions.  On a cold cache (a fresh
    clone, as in CI) this process compiles them afresh, which is the case
    that differed: numba optimises a cached parallel kernel differently, and
    under re-association the two rounded differently (1.3e-15 here, 1e-4
    after 100 steps of the 300-fibre network).  On a warm cache both sides
    load the same code."""
    here = run()
    out = tmp_path / "cached.npy"
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    subprocess.run([sys.executable, "-c", RUN.format(tests=os.path.dirname(__file__)),
                    str(out)], env=env, check=True, timeout=600)
    assert np.array_equal(np.load(out), here)
