"""Atomic file writes: a temporary file in the same folder, then a rename, so a failing writer
never leaves a half-written file and never loses what was there before."""
from __future__ import annotations

import json
import os
from pathlib import Path


TMP = ".tmp"  # infix of the temporary files


def remove_temporaries(folder: Path) -> None:
    """Remove what writers killed half way left under `folder` (their temporary files)."""
    for tmp in Path(folder).rglob(f".*{TMP}*"):
        if tmp.is_file():
            tmp.unlink()


def atomic_path_write(path: Path, write) -> None:
    """Call write(tmp_path), then rename tmp_path onto path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}{TMP}{path.suffix}")  # the suffix kept for writers that read it
    write(tmp)
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_path_write(path, lambda p: p.write_text(text))


def atomic_write_json(path: Path, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, default=float) + "\n")
