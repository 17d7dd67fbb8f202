"""numba's on-disk cache in a folder named by a hash of sph_core's sources.

numba keys a cached function on its own file's time stamp only: a pair pass that inlines the
kernel or an effect's terms from another file keeps its old machine code after that file
changed (docs/known-problems.md). A folder per version of the sources cannot hold such code.
Where NUMBA_CACHE_DIR is set, it is left as it is. Child processes (Dask workers, test
subprocesses) inherit the folder; processes started apart (MPI ranks) find the same one.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import sys
import time
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
KEEP_S = 7 * 86400.0  # folders of other source versions unused this long are removed
ENV = "NUMBA_CACHE_DIR"


def sources_digest(package: Path = PACKAGE) -> str:
    """A hash of every Python file under package: its path in the package and its bytes."""
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def cache_root() -> Path:
    """Where the folders go: $XDG_CACHE_HOME/kolk/numba, else ~/.cache/kolk/numba."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "kolk" / "numba"


def use_source_keyed_cache() -> None:
    """Point numba's cache at this version's folder (made if need be), unless NUMBA_CACHE_DIR is
    set; where the folder cannot be made, numba keeps its own places. Called on importing sph_core,
    before any kernel module is imported (numba picks a function's cache folder as it decorates it)."""
    if os.environ.get(ENV):
        return
    try:
        root = cache_root()
        folder = root / sources_digest()
        folder.mkdir(parents=True, exist_ok=True)
        os.utime(folder)  # in use: not removed by another version's prune
    except (OSError, RuntimeError):  # RuntimeError: no home folder to be found
        return
    os.environ[ENV] = str(folder)
    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba was imported first: it reads its environment again
        config.reload_config()
    prune(root, keep=folder)


def prune(root: Path, keep: Path, now: float | None = None) -> None:
    """Remove the folders under root, other than keep, unused for KEEP_S."""
    now = time.time() if now is None else now
    try:
        others = [d for d in root.iterdir() if d.is_dir() and d != keep]
    except OSError:
        return
    for folder in others:
        try:
            if now - folder.stat().st_mtime > KEEP_S:
                shutil.rmtree(folder, ignore_errors=True)
        except OSError:
            pass
