"""The seed's 3D harbour on 16, 64 and 256 cores, on paper, from figures measured on this machine
(docs/scaling.md says where each comes from). One MPI rank a core, one thread a rank.

    .venv/bin/python benchmarks/scaling_model.py [--json]

Time of a step on P ranks, each owning n = N / P particles in a cube-like box:
    compute   c n (1 + imbalance) + c_particle g         (g ghosts: the cube grown by the reach)
    halo      B g / bandwidth + exchanges x neighbours x latency
    global    reductions x log2(P) x latency
with c the measured seconds per particle-step per core, c_particle the share of it that the
per-particle passes (which also run over ghosts) take, B the bytes sent per ghost per step.
Every message is assumed to cross the network (none stays within a node): pessimistic."""
from __future__ import annotations

import argparse
import json
import math

MEASURED = {  # docs/scaling.md: where each figure was measured
    "particles": 4_635_020,  # scenes/unberthing/harbour_3d.toml at dx = 0.2 m
    "steps": 23_438,  # its 25 s at the measured dt = 1.067e-3 s (c = 90 m/s)
    "compute_s_per_particle_step_core": 4.4e-6,  # harbour_3d on 2 ranks x 1 thread: rank 0's step less exchanges and waits
    "per_particle_share": 0.10,  # stress, kick, drift, ... of the step (kolk bench --profile, 3D)
    "bytes_per_ghost_step": 594.0,  # harbour_3d on 2 ranks: bytes sent / ghosts / list builds
    "exchanges_per_step": 55,  # Alltoallv calls a step: 21 arrays at a rebuild, 21 more to migrate, 13 refreshes
    "reductions_per_step": 6,  # time step, list validity, escapes, checks
    "reach_layers": 2.4,  # (1 + skin) h / dx: the ghosts' depth in particle layers
    "imbalance": 0.10,  # the slowest rank's work above the mean (rebalanced above 10 %)
}
NETWORKS = {"10 Gbit/s Ethernet": (10e9 / 8, 20e-6), "100 Gbit/s InfiniBand": (100e9 / 8, 2e-6)}  # bytes/s, latency


def ghosts(n: float, layers: float) -> float:
    """Particles within `layers` spacings outside a cube of n particles."""
    side = n ** (1.0 / 3.0)
    return (side + 2.0 * layers) ** 3 - side ** 3


def model(m: dict, cores: int, bandwidth: float, latency: float) -> dict:
    n = m["particles"] / cores
    c = m["compute_s_per_particle_step_core"]
    serial = c * m["particles"]
    if cores == 1:
        return {"cores": 1, "step_s": serial, "hours": serial * m["steps"] / 3600, "efficiency": 1.0}
    g = ghosts(n, m["reach_layers"])
    neighbours = min(26, cores - 1)
    compute = c * n * (1.0 + m["imbalance"]) + c * m["per_particle_share"] * g
    halo = m["bytes_per_ghost_step"] * g / bandwidth + m["exchanges_per_step"] * neighbours * latency
    reduce = m["reductions_per_step"] * math.log2(cores) * latency
    step = compute + halo + reduce
    return {"cores": cores, "ghosts_per_rank": g, "ghost_share": g / n, "compute_s": compute, "halo_s": halo,
            "reduce_s": reduce, "step_s": step, "hours": step * m["steps"] / 3600,
            "efficiency": serial / (cores * step)}


def table(m: dict) -> list[dict]:
    rows = []
    for net, (bw, lat) in NETWORKS.items():
        for cores in (1, 16, 64, 256):
            rows.append({"network": net, **model(m, cores, bw, lat)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = table(MEASURED)
    if args.json:
        print(json.dumps({"measured": MEASURED, "rows": rows}))
        return
    print("| network | cores | ghosts a rank (share of owned) | step [s]: compute + halo + reductions | "
          "25 s of the harbour [h] | parallel efficiency |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        if r["cores"] == 1:
            print(f"| | 1 | | {r['step_s']:.2f} | {r['hours']:.0f} | 1 |")
            continue
        print(f"| {r['network']} | {r['cores']} | {r['ghosts_per_rank']:,.0f} ({100 * r['ghost_share']:.0f} %) | "
              f"{r['step_s']:.3f} = {r['compute_s']:.3f} + {r['halo_s']:.4f} + {r['reduce_s']:.5f} | "
              f"{r['hours']:.1f} | {r['efficiency']:.2f} |")


if __name__ == "__main__":
    main()
