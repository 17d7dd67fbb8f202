"""ParaView output: a snapshot's particles as a VTK PolyData file (.vtp) and the run's snapshots
as one time series (.pvd), both written atomically. Open the .pvd in ParaView (File > Open), apply,
and colour by phase, velocity or pressure; the time slider steps through the snapshots."""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from sph_core.atomic import atomic_path_write, atomic_write_text

PVD_NAME = "particles.pvd"  # in the folder that holds snapshots/


def write_vtp(path: Path, data: dict, dim: int) -> Path:
    """Particles as vertices with every per-particle dataset as point data; 2D runs lie in the
    x-z plane (their vertical coordinate becomes z), vectors get three components."""
    import pyvista as pv

    pos = np.zeros((data["position"].shape[0], 3))
    axes = [0, 2] if dim == 2 else [0, 1, 2]
    pos[:, axes] = data["position"]
    cloud = pv.PolyData(pos)
    for name, value in data.items():
        if name == "position":
            continue
        value = np.asarray(value)
        if value.ndim == 2:
            v3 = np.zeros((value.shape[0], 3))
            v3[:, axes] = value
            value = v3
        cloud.point_data[name] = value
    atomic_path_write(path, lambda p: cloud.save(p, binary=True))
    return path


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    """A ParaView collection of (time, file relative to path's folder)."""
    rows = "\n".join(f'    <DataSet timestep="{t:.9g}" part="0" file={quoteattr(f)}/>' for t, f in entries)
    atomic_write_text(path, '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                            f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")


def snapshots_to_vtk(folder: Path) -> Path:
    """Every folder/snapshots/snap_*.h5 as folder/vtk/snap_*.vtp, listed in folder/particles.pvd."""
    import h5py

    folder = Path(folder)
    entries = []
    for snap in sorted((folder / "snapshots").glob("snap_*.h5")):
        with h5py.File(snap, "r") as f:
            data = {k: np.asarray(f[k]) for k in f}
            t, dim = float(f.attrs["time"]), int(f.attrs["dim"])
        vtp = folder / "vtk" / f"{snap.stem}.vtp"
        write_vtp(vtp, data, dim)
        entries.append((t, f"vtk/{vtp.name}"))
    write_pvd(folder / PVD_NAME, entries)
    return folder / PVD_NAME
