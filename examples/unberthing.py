"""A coupled scene run from Python: the first second of the unberthing (scenes/unberthing_2d.toml).

The ship component (its thruster's jet velocity and its sway) drives the SPH harbour section
(scenes/unberthing/harbour_2d.toml) through the coupling's connections. A coupled scene has no
end-time override (`kolk run --until` applies to plain scenes only), so the parsed TOML's
[coupling] end_time is changed before the scene is checked and built (cosim_from_dict, with
the scene's folder for its relative paths). Prints the recorded signals at the end.
1 s (10 macro steps, 15,713 particles): about 80 s here (two threads, the kernels in numba's
cache); `--quick` does one macro step (0.1 s): about 10 s. The full 25 s are `make demo`.

    .venv/bin/python examples/unberthing.py [--quick] [--out runs/examples/unberthing]
"""
import argparse
from pathlib import Path

from coupling.cosim import cosim_from_dict, run_cosim
from sph_core.schema import read_toml

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--quick", action="store_true", help="a smoke-size run (one macro step, 0.1 s)")
ap.add_argument("--out", type=Path, default=Path("runs/examples/unberthing"))
args = ap.parse_args()

path = Path(__file__).resolve().parents[1] / "scenes" / "unberthing_2d.toml"
data = read_toml(path)  # the TOML as a dict
data["coupling"]["end_time"] = 0.1 if args.quick else 1.0  # [s], whole macro steps (0.1 s)
cosim = cosim_from_dict(data, str(path), base_dir=path.parent)
signals = run_cosim(cosim, out=args.out, progress=not args.quick)  # {"time": ..., label: ...}

print(f"{cosim.name}: components {', '.join(cosim.components)}, to t = {signals['time'][-1]:.3g} s")
for label, values in signals.items():
    if label != "time":
        print(f"  {label} = {values[-1]:.4g}")
print(f"time series in {args.out / 'timeseries.h5'}, particle snapshots in {args.out / 'fluid'}")
