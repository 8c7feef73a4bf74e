"""Figures and animations of runs and sweeps (matplotlib, no pyplot state)."""
