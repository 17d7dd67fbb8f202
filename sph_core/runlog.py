"""The run's log file, <out>/run.log: the command, the machine, the package versions, the scene
text, progress at each snapshot and the timings at the end."""
from __future__ import annotations

import logging
import platform
import resource
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

LOG_NAME = "run.log"
PACKAGES = ("kolk", "numpy", "numba", "scipy", "h5py", "pyvista", "fmpy")


def peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def versions() -> dict:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


class RunLog:
    """Lines written and flushed one by one to <out>/run.log (a run that fails keeps its log)."""

    def __init__(self, out: str | Path, scene_source: str, append: bool = False):
        """append: go on with the log of a run that is resumed."""
        import numba

        path = Path(out) / LOG_NAME
        path.parent.mkdir(parents=True, exist_ok=True)
        self._logger = logging.getLogger(f"kolk.run.{id(self)}")
        self._logger.propagate = False
        self._logger.setLevel(logging.INFO)
        self._handler = logging.FileHandler(path, mode="a" if append else "w", encoding="utf-8")
        self._handler.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
        self._logger.addHandler(self._handler)
        self.info("command: %s", " ".join(sys.argv))
        self.info("machine: %s, %s, numba threads %d", platform.node(), platform.platform(),
                  numba.get_num_threads())
        self.info("versions: %s", ", ".join(f"{k} {v}" for k, v in versions().items()))
        text = Path(scene_source).read_text() if Path(scene_source).is_file() else "(not a file)"
        self.info("scene %s:\n%s", scene_source, text.rstrip())

    def info(self, msg: str, *args) -> None:
        self._logger.info(msg, *args)

    def close(self) -> None:
        self._logger.removeHandler(self._handler)
        self._handler.close()
