"""Fibre dynamics: the `Simulation` of fibres in a background flow, the flows, Brownian fibres."""
