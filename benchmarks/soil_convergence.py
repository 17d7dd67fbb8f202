"""Which numerical choice carries the dx-dependence of a soil collapse (issue #26): the 2D
granular collapse or the 3D sand column at several spacings, once per candidate
(coupling.validation.soil_convergence.candidate: each a change of the seed's set-up). Prints one
JSON line per run; docs/accuracy-cost.md has the figures.

    python benchmarks/soil_convergence.py [--case granular|sand-column] [--dx 0.004,0.00283,0.002]
                                          [--only seed,mu_max_3000]
"""
from __future__ import annotations

import argparse
import json

from coupling.validation.soil_convergence import CANDIDATES, one


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", choices=("granular", "sand-column"), default="granular")
    ap.add_argument("--dx", help="spacings [m], comma-separated (default 0.004,0.00283,0.002; sand-column 0.005)")
    ap.add_argument("--only", default=",".join(CANDIDATES), help=f"candidates (default all: {', '.join(CANDIDATES)})")
    args = ap.parse_args()
    unknown = sorted(set(args.only.split(",")) - set(CANDIDATES))
    if unknown:
        ap.error(f"--only {args.only}: no candidate {', '.join(unknown)} (candidates: {', '.join(CANDIDATES)})")
    text = args.dx or ("0.004,0.00283,0.002" if args.case == "granular" else "0.005")
    try:
        dxs = [float(x) for x in text.split(",")]
    except ValueError:
        ap.error(f"--dx {text}: expected spacings in metres, comma-separated")
    if not all(dx > 0 for dx in dxs):
        ap.error(f"--dx {text}: spacings must be > 0")
    for name in args.only.split(","):
        for dx in dxs:
            print(json.dumps(one(name, dx, args.case)), flush=True)


if __name__ == "__main__":
    main()
