"""A scene file run from Python: the Martin & Moyce dam break (scenes/dambreak_2d.toml).

Shows the public API: load_scene reads and checks the TOML, Scene.with_overrides changes its
spacing and end time (what `kolk run --dx --until` does), run_scene steps it and writes the run
folder, and the time series of the scene's monitors is read back and plotted (front.png).
At dx = a/10 = 0.0057 m (half the scene's resolution: 848 particles with the walls) to
t = 0.4 s: about 5 s here once numba has cached the kernels (the first run compiles them:
about 40 s); `--quick` runs to 0.05 s.

    .venv/bin/python examples/dambreak.py [--quick] [--out runs/examples/dambreak]
"""
import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no screen needed
import matplotlib.pyplot as plt

from sph_core import load_scene, run_scene
from sph_core.output import read_timeseries

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--quick", action="store_true", help="a smoke-size run (0.05 s)")
ap.add_argument("--out", type=Path, default=Path("runs/examples/dambreak"))
args = ap.parse_args()

scene = load_scene(Path(__file__).resolve().parents[1] / "scenes" / "dambreak_2d.toml")
scene = scene.with_overrides(dx=0.005715, end_time=0.05 if args.quick else 0.4)  # a / 10
summary = run_scene(scene, args.out, progress=not args.quick)
print(f"{summary['particles']} particles, {summary['steps']} steps to t = {summary['sim_time']:.3g} s "
      f"in {summary['wall_s']:.1f} s")

ts = read_timeseries(args.out / "timeseries.h5")  # time and every [[monitors]] entry
for t, x in list(zip(ts["time"], ts["front"]))[:: max(1, len(ts["time"]) // 5)]:
    print(f"t = {t:.3f} s: surge front at x = {x:.4f} m")
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(ts["time"], ts["front"])
ax.set(xlabel="t [s]", ylabel="surge front x [m]", title=scene.name)
fig.savefig(args.out / "front.png", dpi=100)
print(f"figure: {args.out / 'front.png'}")
