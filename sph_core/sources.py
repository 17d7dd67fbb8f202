"""Momentum-source regions: the thruster jet of seed sec. 4.1. Each step, fluid
particles inside a region get the acceleration that brings them to the jet velocity
within that step; here the velocity is set to it after the closing kick, and their
acceleration is zeroed so the next opening kick keeps it. A region with an edge band
(`[[sources]] edge`, in spacings) blends the jet in across its faces instead of switching
it on across one spacing: the velocity jump at a sharp face turns into density noise of
up to 10 % next to it (docs/stability.md)."""
import math

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def jet_weight(d, edge):
    """Share of the jet velocity at distance d inside a region's nearest face (d < 0 outside):
    1 inside and 0 outside a sharp region (edge = 0); across a band `edge` wide centred on the
    face, smoothstep from 0 to 1 (1/2 on the face: the region's flux is kept to first order)."""
    if edge == 0.0:
        return 1.0 if d >= 0.0 else 0.0
    q = min(max(d / edge + 0.5, 0.0), 1.0)
    return q * q * (3.0 - 2.0 * q)


@njit(cache=True, parallel=True)
def impose_jets(pos, vel, acc, group, lower, upper, velocity, edge):
    """Fluid particles in box k (lower[k], upper[k]; an axis with lower = upper is not one of
    the region's, as z in 2D) take velocity[k], in full where jet_weight is 1; where it is w < 1
    they go w of the way to it and keep 1 - w of their acceleration. The first region that
    reaches a particle acts on it."""
    for i in prange(group.size):
        if group[i] >= 0:
            continue
        for k in range(lower.shape[0]):
            d = math.inf
            for c in range(3):
                if upper[k, c] > lower[k, c]:
                    d = min(d, pos[i, c] - lower[k, c], upper[k, c] - pos[i, c])
            wgt = jet_weight(d, edge[k])
            if wgt == 0.0:
                continue
            if wgt == 1.0:  # set, not blended: exactly the jet velocity
                for c in range(3):
                    vel[i, c] = velocity[k, c]
                    acc[i, c] = 0.0
            else:
                for c in range(3):
                    vel[i, c] += wgt * (velocity[k, c] - vel[i, c])
                    acc[i, c] *= 1.0 - wgt
            break


class Jets:
    """The scene's momentum-source regions, their speeds set from outside between steps."""

    def __init__(self, scene, groups: list[str]):
        src = scene.sources
        self.names = [x.name for x in src]
        self.lower0 = np.array([x.lower for x in src], dtype=np.float64).reshape(-1, 3)
        self.upper0 = np.array([x.upper for x in src], dtype=np.float64).reshape(-1, 3)
        self.direction = np.array([x.direction for x in src], dtype=np.float64).reshape(-1, 3)
        self.speed = np.array([x.speed for x in src], dtype=np.float64)
        self.edge = np.array([x.edge * scene.dx for x in src], dtype=np.float64)
        self.group = [None if x.group is None else groups.index(x.group) for x in src]

    def set_speed(self, name: str, speed: float) -> None:
        """Jet speed [m/s] along the source's direction, held until set again."""
        if name not in self.names:
            raise KeyError(f"no source {name!r} (sources: {self.names})")
        self.speed[self.names.index(name)] = float(speed)

    def impose(self, p, acc, disp) -> None:
        """The jets on the fluid (regions following their wall group's displacement disp)."""
        shift = np.array([disp[g] if g is not None else np.zeros(3) for g in self.group])
        impose_jets(p.pos, p.vel, acc, p.group, self.lower0 + shift, self.upper0 + shift,
                    self.direction * self.speed[:, None], self.edge)
