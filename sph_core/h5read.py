"""Reading the HDF5 files a run wrote or a scene names: every failure a one-line SceneError
naming the file (a missing, truncated or damaged file; a missing dataset or attribute)."""
from __future__ import annotations

import re
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import h5py
import numpy as np

from sph_core.schema import SceneError


class H5ReadError(SceneError):
    """An HDF5 file that cannot be read; `reason` is the message without the file's name."""

    def __init__(self, path: Path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path = path
        self.reason = reason


def _why(error: Exception) -> str:
    """h5py's reason, one line: the text in its outermost parentheses when there is one."""
    text = " ".join(str(error).split())
    found = re.search(r"\((.*)\)", text)
    return found.group(1) if found else text


def _open(path: Path, what: str) -> h5py.File:
    if path.is_dir():
        raise H5ReadError(path, f"is a folder, not a {what}")
    if not path.exists():
        raise H5ReadError(path, "no such file")
    try:
        return h5py.File(path, "r")
    except PermissionError:
        raise H5ReadError(path, "cannot read it: permission denied") from None
    except OSError as e:
        raise H5ReadError(path, f"not a readable HDF5 file (truncated or damaged?): {_why(e)}") from None


@contextmanager
def open_h5(path: str | Path, what: str = "file") -> Iterator[h5py.File]:
    """The HDF5 file at path, open for reading. `what` names it in messages ("snapshot").
    An OSError inside the block (a read that hits a damaged part) is the same one-line error."""
    path = Path(path)
    f = _open(path, what)
    try:
        yield f
    except OSError as e:
        raise H5ReadError(path, f"not a readable HDF5 file (truncated or damaged?): {_why(e)}") from None
    finally:
        f.close()


def datasets(group: h5py.Group) -> list[str]:
    """Paths of the datasets under group, depth first."""
    found: list[str] = []
    group.visititems(lambda name, obj: found.append(name) if isinstance(obj, h5py.Dataset) else None)
    return found


def listing(f: h5py.File, most: int = 10) -> str:
    """"datasets there: a, b, ..." for messages."""
    names = datasets(f)
    more = f", ... ({len(names)} in all)" if len(names) > most else ""
    return f"datasets there: {', '.join(names[:most]) or 'none'}{more}"


def dataset(f: h5py.File, name: str, what: str = "file") -> h5py.Dataset:
    """The dataset `name` of f; a missing one, or a group, is an H5ReadError."""
    path = Path(f.filename)
    obj = f.get(name) if name.strip("/") else f
    if obj is None:
        raise H5ReadError(path, f"{what} lacks dataset {name!r} ({listing(f)})")
    if not isinstance(obj, h5py.Dataset):
        raise H5ReadError(path, f"{name!r} is a group, not a dataset ({listing(f)})")
    return obj


def numbers(f: h5py.File, name: str, what: str = "file") -> np.ndarray:
    """The dataset `name` of f as float64; a missing or non-numeric one is an H5ReadError."""
    ds = dataset(f, name, what)
    if ds.dtype.kind not in "biuf":
        raise H5ReadError(Path(f.filename), f"dataset {name!r} holds {ds.dtype} data, expected numbers")
    return np.asarray(ds, dtype=np.float64)


def attribute(f: h5py.File, name: str, what: str = "file", default: Any = None) -> Any:
    """The attribute `name` of f's root; when missing, default, or an H5ReadError if None."""
    if name in f.attrs:
        return f.attrs[name]
    if default is None:
        raise H5ReadError(Path(f.filename), f"{what} lacks attribute {name!r}")
    return default
