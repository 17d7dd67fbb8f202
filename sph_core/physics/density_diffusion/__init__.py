"""Density diffusion in the continuity equation."""
