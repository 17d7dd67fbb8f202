"""What the validation cases share: reference data, plotting, run bookkeeping."""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from coupling.report.plotting import pyplot, save_figure  # noqa: F401  (the cases' plotting)
from sph_core.atomic import atomic_path_write, atomic_write_json


def reference_dir() -> Path:
    """../shared/reference beside the repository, or $KOLK_REFERENCE."""
    env = os.environ.get("KOLK_REFERENCE")
    d = Path(env) if env else Path(__file__).resolve().parents[2].parent / "shared" / "reference"
    if not d.is_dir():
        raise FileNotFoundError(f"reference data folder not found: {d} (set KOLK_REFERENCE)")
    return d


def read_csv(name: str) -> dict:
    """Columns of a reference CSV (comment lines start with '#'), by header name."""
    path = reference_dir() / name
    lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    header = lines[0].split(",")
    rows = [[float(x) if x.strip() else np.nan for x in ln.split(",")] for ln in lines[1:]]
    data = np.array(rows)
    return {h: data[:, k] for k, h in enumerate(header)}


class Stopwatch:
    def __enter__(self):
        self.t0 = time.perf_counter()
        return self

    def elapsed(self) -> float:
        """Seconds since the watch started (inside the with block)."""
        return time.perf_counter() - self.t0

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self.t0


def save_run_files(json_path: Path, figures: dict, npz_path: Path, arrays: dict) -> None:
    """A finished run, each file written atomically: its arrays (.npz), then its figures
    (.json, written last: a run whose JSON is there is complete)."""
    def write(path):
        with open(path, "wb") as f:
            np.savez(f, **arrays)

    atomic_path_write(npz_path, write)
    atomic_write_json(json_path, figures)


def load_run_files(json_path: Path, npz_path: Path) -> tuple[dict, dict]:
    """The figures and arrays save_run_files wrote."""
    with np.load(npz_path) as a:
        return json.loads(json_path.read_text()), {k: a[k] for k in a.files}
