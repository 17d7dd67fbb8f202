"""numba's cache lives in a folder named by a hash of sph_core's sources (sph_core.jit_cache), so a
change to a file a kernel inlines cannot leave old machine code in use."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from sph_core import jit_cache

ROOT = Path(__file__).resolve().parents[1]

PROGRAM = """
import json, sys
if sys.argv[1] == "numba first":
    import numba
import sph_core  # points numba's cache at its folder
import numba, numpy as np
from sph_core import kernel
kernel.w_array(np.array([0.1, 0.5]), 1.0, 2)  # compiles and caches
print(json.dumps({"cache_dir": numba.config.CACHE_DIR}))
"""


def copy_sources(dst: Path) -> Path:
    shutil.copytree(jit_cache.PACKAGE, dst, ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def test_the_digest_changes_with_any_byte_or_name_of_a_source_file(tmp_path):
    copy = copy_sources(tmp_path / "sph_core")
    assert jit_cache.sources_digest(copy) == jit_cache.sources_digest()
    kernel = copy / "kernel.py"
    kernel.write_text(kernel.read_text().replace("(1 / h)", "(1.0 / h)", 1))
    edited = jit_cache.sources_digest(copy)
    assert edited != jit_cache.sources_digest()
    (copy / "linalg.py").rename(copy / "linalg2.py")
    assert jit_cache.sources_digest(copy) not in (edited, jit_cache.sources_digest())


def run(order: str, env: dict) -> dict:
    r = subprocess.run([sys.executable, "-c", PROGRAM, order], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.splitlines()[-1])


def test_importing_sph_core_points_numba_at_the_folder_of_its_sources(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != jit_cache.ENV}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    folder = tmp_path / "kolk" / "numba" / jit_cache.sources_digest()
    for order in ("sph_core first", "numba first"):
        out = run(order, env)
        assert Path(out["cache_dir"]) == folder
    assert any(p.name.startswith("kernel._on_array") for p in folder.rglob("*.nbi"))


def test_a_numba_cache_dir_the_user_set_is_kept(tmp_path):
    mine = tmp_path / "mine"
    out = run("sph_core first", {**os.environ, jit_cache.ENV: str(mine), "XDG_CACHE_HOME": str(tmp_path)})
    assert Path(out["cache_dir"]) == mine
    assert not (tmp_path / "kolk").exists()


def test_prune_removes_only_other_versions_unused_for_a_week(tmp_path):
    now = time.time()
    names = {"old": now - jit_cache.KEEP_S - 60, "recent": now - 60, "current": now - 2 * jit_cache.KEEP_S}
    for name, stamp in names.items():
        (tmp_path / name / "sub").mkdir(parents=True)
        os.utime(tmp_path / name, (stamp, stamp))
    jit_cache.prune(tmp_path, keep=tmp_path / "current", now=now)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["current", "recent"]
