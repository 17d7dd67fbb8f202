"""Which numerical choice carries the dx-dependence of a soil collapse (issue #26): the 2D
granular collapse or the 3D sand column at several spacings, once per candidate
(coupling.validation.soil_convergence.candidate: each a change of the seed's set-up). Prints one
JSON line per run; docs/accuracy-cost.md has the figures.

    python benchmarks/soil_convergence.py [--case granular|sand-column] [--dx 0.004,0.00283,0.002]
                                          [--only seed,mu_max_3000] [--keep DIR]

--keep DIR saves each run's deposit, front over time and sand at fixed times (npz);
--figure PNG draws the deposits kept in --keep DIR and prints their measures (no runs).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from coupling.validation.soil_convergence import CANDIDATES, deposit_measures, kept_run, known, one, profile_figure


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", choices=("granular", "sand-column"), default="granular")
    ap.add_argument("--dx", help="spacings [m], comma-separated (default 0.004,0.00283,0.002; sand-column 0.005)")
    ap.add_argument("--only", default=",".join(CANDIDATES), help=f"candidates, or candidates joined by + (default all: {', '.join(CANDIDATES)})")
    ap.add_argument("--keep", help="a folder for each run's deposit and history (npz)")
    ap.add_argument("--figure", help="with --keep: draw the kept deposits' thickness profiles to this PNG, run nothing")
    args = ap.parse_args()
    if args.figure:
        kept = sorted(Path(args.keep or "").glob("*.npz"))
        if not args.keep or not kept:
            ap.error(f"--figure needs --keep DIR with kept runs (found none in {args.keep!r})")
        for path in kept:
            try:
                case, name, dx, pos = kept_run(path)
            except (KeyError, ValueError, OSError) as e:
                ap.error(f"--keep {args.keep}: {path.name} is not a run kept by --keep ({e})")
            print(json.dumps({"case": case, "candidate": name, "dx": dx, **deposit_measures(case, dx, pos)}))
        print(profile_figure(kept, Path(args.figure)))
        return
    unknown = sorted(name for name in set(args.only.split(",")) if not known(name))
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
            print(json.dumps(one(name, dx, args.case, args.keep)), flush=True)


if __name__ == "__main__":
    main()
