"""Runs on a network file: one oscillatory-shear run with its checkpoints and dataset."""
