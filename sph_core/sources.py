"""Momentum-source regions: the thruster jet of seed sec. 4.1. Each step, fluid
particles inside a region get the acceleration that brings them to the jet velocity
within that step; here the velocity is set to it after the closing kick, and their
acceleration is zeroed so the next opening kick keeps it. A region with an edge band
(`[[sources]] edge`, in spacings) blends the jet in across its faces instead of switching
it on across one spacing: the velocity jump at a sharp face turns into density noise of
up to 10 % next to it (docs/stability.md)."""
import math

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
