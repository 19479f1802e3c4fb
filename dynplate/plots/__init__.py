"""Figures (matplotlib, without pyplot): trajectories, Brownian paths, suspension sweeps, phase diagrams."""
