"""The viscous stress a wall particle passes on to the fluid."""
