"""Physical constants used across packages; no imports, so waves can share them without numba."""

G = 9.81  # standard gravity [m/s^2]: the project's one value
