"""Point snapshots of an MPM run for ParaView: one VTU per output time plus a PVD series.

meshio cannot write VTP, so each snapshot is a VTU of VTK_VERTEX cells (one per point),
which ParaView shows exactly like a point cloud. The writer is a ``progress(t, state)``
callback for :func:`solvers.mpm.run.run`, so the solver needs no change; the PVD file is
rewritten after every snapshot, so it is valid even if the run stops early.

Point data written (SI units):

- ``velocity`` (3) m/s, ``speed`` m/s
- ``stress`` (6: xx, yy, zz, yz, xz, xy) Pa, ``von_mises`` Pa, ``pressure`` Pa (``-tr sigma / 3``)
- ``F`` (9, row-major), ``J`` = det F, ``green_strain`` (6, same order as ``stress``),
  ``equivalent_strain`` (von Mises equivalent of the deviatoric Green strain)
- ``status`` (int32: 0 ok, 1 failed, 2 inverted), ``mass`` kg, ``volume`` m^3 (current)

Examples
--------
>>> import tempfile, numpy as np
>>> from types import SimpleNamespace
>>> from solvers.mpm.output import SnapshotWriter
>>> n = 4
>>> st = SimpleNamespace(x=np.random.default_rng(0).random((n, 3)), v=np.zeros((n, 3)),
...                      sigma=np.zeros((n, 3, 3)), F=np.tile(np.eye(3), (n, 1, 1)),
...                      status=np.zeros(n, np.int8), mass=np.ones(n), volume0=np.ones(n))
>>> with tempfile.TemporaryDirectory() as d:
...     w = SnapshotWriter(d, name="demo")
...     w(0.0, st); w(1e-6, st)
...     len(w.files), w.pvd.name
(2, 'demo.pvd')
"""

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["SnapshotWriter", "point_fields", "chain"]

_VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


def point_fields(state):
    """Derived point data of an MPM state (see the module notes), a dict of arrays."""
    s = np.asarray(state.sigma, float)
    F = np.asarray(state.F, float)
    n = len(s)
    tr = np.trace(s, axis1=1, axis2=2)
    dev = s - tr[:, None, None] / 3.0 * np.eye(3)
    vm = np.sqrt(1.5 * np.einsum("nij,nij->n", dev, dev))
    J = np.linalg.det(F)
    E = 0.5 * (np.einsum("nki,nkj->nij", F, F) - np.eye(3))
    Edev = E - np.trace(E, axis1=1, axis2=2)[:, None, None] / 3.0 * np.eye(3)
    v = np.asarray(state.v, float)
    return {
        "velocity": v, "speed": np.linalg.norm(v, axis=1),
        "stress": np.stack([s[:, i, j] for i, j in _VOIGT], axis=1), "von_mises": vm, "pressure": -tr / 3.0,
        "F": F.reshape(n, 9), "J": J,
        "green_strain": np.stack([E[:, i, j] for i, j in _VOIGT], axis=1),
        "equivalent_strain": np.sqrt(2.0 / 3.0 * np.einsum("nij,nij->n", Edev, Edev)),
        "status": np.asarray(state.status).astype(np.int32),
        "mass": np.asarray(state.mass, float), "volume": np.asarray(state.volume0, float) * J,
    }


class SnapshotWriter:
    """``progress(t, state)`` callback writing point snapshots and a PVD series.

    Parameters
    ----------
    directory : str or Path
        Output folder (created).
    name : str
        File stem: snapshots ``{name}_{k:05d}.vtu``, series ``{name}.pvd``.
    every : int
        Write one call in ``every`` (1: every output time of the run).

    Attributes
    ----------
    files : list of Path
        Snapshots written so far.
    times : list of float
        Their times (s).
    pvd : Path
        The series file.
    """

    def __init__(self, directory, *, name="points", every=1):
        if int(every) < 1:
            raise ValueError(f"every must be >= 1, got {every!r}")
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.name = str(name)
        self.every = int(every)
        self.files, self.times = [], []
        self.pvd = self.directory / f"{self.name}.pvd"
        self._calls = 0

    def __call__(self, t, state):
        import meshio

        k = self._calls
        self._calls += 1
        if k % self.every:
            return
        n = len(state.x)
        path = self.directory / f"{self.name}_{len(self.files):05d}.vtu"
        cells = [("vertex", np.arange(n, dtype=np.int64).reshape(n, 1))]
        meshio.write(path, meshio.Mesh(np.asarray(state.x, float), cells, point_data=point_fields(state)),
                     binary=True)
        self.files.append(path)
        self.times.append(float(t))
        self._write_pvd()

    def _write_pvd(self):
        rows = "\n".join(f'    <DataSet timestep="{t:.9g}" part="0" file={quoteattr(p.name)}/>'
                         for t, p in zip(self.times, self.files, strict=True))
        self.pvd.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                            f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")


def chain(*callbacks):
    """One ``progress(t, state)`` callback calling each of ``callbacks`` (``None`` skipped) in order."""
    cbs = [c for c in callbacks if c is not None]

    def progress(t, state):
        for c in cbs:
            c(t, state)

    return progress
