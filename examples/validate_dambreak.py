"""A validation case run from Python: the dam break against Martin & Moyce (1952).

coupling.validation.dambreak.run builds the case's scene in code, runs it, and compares the
surge front and the residual column height with the experiment's tables at their marks; this is
what `kolk validate dambreak --dx 0.0028575` does. Runs at the case's coarsest spacing, dx = a/20
(the seed's 800 water particles), to its end (t = 0.6 s): about 10 s here once numba has cached
the kernels. `--quick` stops at t = 0.1 s (the early marks only). Needs the reference
data (../shared/reference beside the repository, or $KOLK_REFERENCE).

    .venv/bin/python examples/validate_dambreak.py [--quick] [--out runs/examples/validate_dambreak]
"""
import argparse
from pathlib import Path

from coupling.validation import dambreak

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--quick", action="store_true", help="a smoke-size run (to t = 0.1 s)")
ap.add_argument("--out", type=Path, default=Path("runs/examples/validate_dambreak"))
args = ap.parse_args()

coarsest = max(dambreak.RESOLUTIONS)  # a/20
result = dambreak.run(dx=coarsest, out=args.out, progress=not args.quick,
                      end_time=0.1 if args.quick else dambreak.END)
print(dambreak.describe(result))  # what `kolk validate dambreak` prints
r = result["runs"][0]
print(f"front RMS error {100 * r['front_rms_rel']:.1f} %, height RMS error {100 * r['height_rms_rel']:.1f} %")
