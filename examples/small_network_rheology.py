"""Oscillatory shear of a small cross-linked double network and its moduli.

A random network of 12 straight fibres in a periodic box (every fibre
cross-linked; two subnetworks of 6 fibres with different bending stiffness),
two cycles of oscillatory shear at 100% strain with implicit links and
steric repulsion, then the first-harmonic moduli from the last cycle.
Stresses are in units of mu f (solvent viscosity times frequency).

    python examples/small_network_rheology.py [OUT.nc]

Runs in well under a minute on one core (most of it compiling the kernels
the first time).
"""

import sys

import numpy as np

import fibrenet
from fibrenet.analysis.analyse import analyse_run
from fibrenet.networks.random import random_network

net = random_network(12, box=1.0, n_tangent=8, radius=0.02, link_cutoff=0.3, seed=1)
links_per_fibre = np.bincount(net.link_fibres.ravel(), minlength=net.n_fibres)
print(f"{net.n_fibres} fibres, {net.n_links} links ({links_per_fibre.min()}-"
      f"{links_per_fibre.max()} per fibre), subnetworks {np.bincount(net.groups).tolist()}")

amplitude = 1.0
sim = fibrenet.Simulation(
    net.positions, radius=net.radius,
    bending_stiffness=np.array([6.557, 1.311])[net.groups],  # EI per fibre: l_p 10 and 2
    groups=net.groups,
    flow=fibrenet.OscillatoryShear(amplitude=amplitude, frequency=1.0),
    links=net.links, crosslink_stiffness=800.0, link_scheme="implicit",
    sterics=fibrenet.Sterics(eps0=10.0),
    box=net.box,                           # volume defaults to box**3
    dt=1e-2, time_scheme="bdf2")
ds = sim.advance(2.0)                      # 200 steps, stress sampled 100 times a cycle

run = ds.assign(shear_stress=ds.stress.sel(row="x", col="y"))
run.attrs.update(amplitude=amplitude, frequency=1.0)
metrics = analyse_run(run[["shear_stress"]].assign_attrs(run.attrs), n_cycles=1)
print(f"G'_1 = {float(metrics.G1_storage):.4g} mu f, G''_1 = {float(metrics.G1_loss):.4g} mu f, "
      f"I3/I1 = {float(metrics.I3_I1):.3g}")
print(f"closest steric approach {sim.min_steric_distance:.3g} (radius {net.radius})")
if len(sys.argv) > 1:
    ds.to_netcdf(sys.argv[1])
    print(f"wrote {sys.argv[1]}")
