#!/usr/bin/env bash
# Side by side on this machine: PySPH 1.0b2's 2D dam break (pysph.examples.dam_break_2d, WCSPH)
# against `kolk bench` (2D dam break, water core) at the same particle count, in one session.
# Installs PySPH into its own venv the first time (its sdist builds in about 5 minutes).
#   benchmarks/vs_pysph.sh            # dx = 0.01 (25,153 particles), 2 threads, 500 steps
#   DX=0.02 THREADS=1 STEPS=300 benchmarks/vs_pysph.sh
# Prints both results and the ratio kolk / PySPH of particle-steps per second; the last line
# is one JSON object.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
venv=${PYSPH_VENV:-$root/.venv-pysph}
dx=${DX:-0.01}
threads=${THREADS:-2}
steps=${STEPS:-500}
kolk=${KOLK:-$root/.venv/bin/kolk}

if ! "$venv/bin/python" -c "import pysph" 2>/dev/null; then
    echo "installing PySPH 1.0b2 into $venv (about 5 minutes)..." >&2
    python3.11 -m venv "$venv"
    "$venv/bin/pip" install --quiet --upgrade pip
    "$venv/bin/pip" install --quiet "pysph==1.0b2"
fi
test -x "$kolk" || make -C "$root" venv >&2

export OMP_NUM_THREADS=$threads OMP_WAIT_POLICY=passive  # PySPH's OpenMP spin-waits otherwise
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# the first run compiles PySPH's generated code (cached in ~/.pysph); time the second
"$venv/bin/python" "$here/pysph_dam_break.py" --openmp --dx "$dx" --max-steps 5 --disable-output \
    -q -d "$work/warm" > /dev/null
pysph=$("$venv/bin/python" "$here/pysph_dam_break.py" --openmp --dx "$dx" --max-steps "$steps" \
    --disable-output -q -d "$work/run" | tail -n 1)
n=$(python3 -c 'import json, sys; print(json.loads(sys.argv[1])["particles"])' "$pysph")
ours=$("$kolk" bench --particles "$n" --threads "$threads" --steps "$steps" --json | tail -n 1)
python3 - "$pysph" "$ours" <<'PY'
import json
import sys

theirs, ours = (json.loads(a) for a in sys.argv[1:3])
ratio = ours["particle_steps_per_s"] / theirs["particle_steps_per_s"]
print(f"PySPH 1.0b2: {theirs['particles']:,} particles, {theirs['steps']} steps in {theirs['wall_s']:.2f} s = "
      f"{theirs['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s")
print(f"kolk:        {ours['particles']:,} particles, {ours['steps']} steps in {ours['wall_s']:.2f} s = "
      f"{ours['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s ({ours['threads']} threads)")
print(f"ratio kolk / PySPH: {ratio:.2f}")
print(json.dumps({"pysph": theirs, "kolk": ours, "ratio": ratio}))
PY
