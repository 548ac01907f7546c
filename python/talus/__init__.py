"""talus from Python: cases, simulations with their state as numpy arrays,
runs and their folders.

The solver is the Rust library's (the same code as the ``talus`` command
line); this package is a thin layer over it.

>>> import talus
>>> case = talus.Case.load("cases/bui2008.toml", overrides={"resolution.dx": 0.01})
>>> sim = case.simulation()
>>> sim.run(until=0.05)
>>> sim.positions.shape          # (particles, 2): x and z in 2D
(200, 2)
>>> run = talus.run(case, out="out/bui-coarse")
>>> run.summary["headline"]["front_m"]

See docs/python.md.
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Tuple, Union

import numpy as np

from . import _talus
from ._talus import CaseError, Diverged, Simulation, set_threads

__all__ = [
    "Case",
    "CaseError",
    "Diverged",
    "Raster",
    "Run",
    "Simulation",
    "open_run",
    "resume",
    "run",
    "set_threads",
]

PathLike = Union[str, os.PathLike]


def _toml_value(value: Any) -> str:
    """A Python value as a TOML value (the right side of ``--set KEY=VALUE``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {value!r} ({type(value).__name__}) as a case value")


class Case:
    """A validated case file. ``Case.load(path, overrides={...})`` reads it
    with ``--set``-style overrides by dotted key; a bad case raises
    ``CaseError`` with the file, the key and what was expected."""

    def __init__(self, inner: _talus.Case):
        self._inner = inner

    @classmethod
    def load(cls, path: PathLike, overrides: Optional[Mapping[str, Any]] = None) -> "Case":
        sets = [f"{k}={_toml_value(v)}" for k, v in (overrides or {}).items()]
        return cls(_talus.Case.load(os.fspath(path), sets))

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def dimension(self) -> int:
        return self._inner.dimension

    @property
    def settings(self) -> Dict[str, Any]:
        """The case with every default resolved (summary.json ``settings``)."""
        return json.loads(self._inner.settings_json())

    def to_toml(self) -> str:
        """The case as a case file: loading it gives this case again."""
        return self._inner.to_toml()

    def check(self) -> Dict[str, Any]:
        """``talus check``: particle counts, neighbours, time step, steps and
        the wall time and memory estimated from three timed steps."""
        return self._inner.check()

    def simulation(self, device: str = "cpu") -> Simulation:
        """The simulation of this case at t = 0, its steps taken on
        ``device``: ``"cpu"`` (the CPU's threads) or ``"gpu"`` (as ``talus
        run --device gpu``; the state comes back to the arrays after each
        ``step`` or ``run`` call)."""
        return self._inner.simulation(device)

    def __repr__(self) -> str:
        return f"talus.Case({self.name!r}, {self.dimension}D)"


@dataclass
class Raster:
    """A raster of a run: ``values`` rows from the north (NaN for no data)
    and its georeference: ``transform`` in the affine order of rasterio and
    GDAL, ``(cell, 0, x_left, 0, -cell, y_top)``, and ``crs`` as
    ``"EPSG:code"`` (None where the file does not say, as ESRI ASCII grids)."""

    values: np.ndarray
    transform: Tuple[float, float, float, float, float, float]
    crs: Optional[str]
    nodata: float

    @classmethod
    def read(cls, path: PathLike) -> "Raster":
        r = _talus.read_raster(os.fspath(path))
        nrows = r["values"].shape[0]
        top = r["y0"] + nrows * r["cell"]
        return cls(
            values=r["values"],
            transform=(r["cell"], 0.0, r["x0"], 0.0, -r["cell"], top),
            crs=f"EPSG:{r['epsg']}" if r["epsg"] is not None else None,
            nodata=r["nodata"],
        )

    @property
    def x(self) -> np.ndarray:
        """Cell-centre x coordinates of the columns."""
        a, _, c = self.transform[:3]
        return c + a * (np.arange(self.values.shape[1]) + 0.5)

    @property
    def y(self) -> np.ndarray:
        """Cell-centre y coordinates of the rows (north first)."""
        _, _, _, _, e, f = self.transform
        return f + e * (np.arange(self.values.shape[0]) + 0.5)

    def to_xarray(self, name: str = "value"):
        """An ``xarray.DataArray`` with x and y coordinates (needs xarray)."""
        import xarray as xr

        da = xr.DataArray(self.values, coords={"y": self.y, "x": self.x}, dims=("y", "x"), name=name)
        da.attrs["transform"] = self.transform
        if self.crs:
            da.attrs["crs"] = self.crs
        return da


def _read_csv(path: Path) -> Dict[str, np.ndarray]:
    """A CSV with a header as a dict of arrays: numbers as float64 (empty
    cells NaN), other columns (final.csv's ``kind``) as strings."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    columns = list(zip(*body)) if body else [()] * len(header)

    def array(col):
        try:
            return np.array([float(v) if v != "" else math.nan for v in col], dtype=float)
        except ValueError:
            return np.array(col, dtype=str)

    return {name: array(col) for name, col in zip(header, columns)}


_RASTERS = (
    "deposit_thickness",
    "max_depth",
    "max_speed",
    "max_energy",
    "max_pressure",
    "arrival_time",
    "release_thickness",
)


class Run:
    """A run folder written by ``talus run`` (or ``talus.run``): its
    ``summary`` (dict), ``series`` and ``final`` (dicts of numpy arrays, one
    per CSV column), for field cases its hazard ``rasters`` (name ->
    ``Raster``), and the paths of its ``report`` page and ``animation``."""

    def __init__(self, folder: PathLike):
        self.folder = Path(folder)
        summary = self.folder / "summary.json"
        if not summary.is_file():
            raise FileNotFoundError(f"{summary}: not a talus run folder (no summary.json)")
        self.summary: Dict[str, Any] = json.loads(summary.read_text())
        self._series: Optional[Dict[str, np.ndarray]] = None
        self._final: Optional[Dict[str, np.ndarray]] = None

    @property
    def status(self) -> str:
        return self.summary["status"]

    @property
    def series(self) -> Dict[str, np.ndarray]:
        """series.csv: t, step, dt, kinetic_energy, max_speed, front, ..."""
        if self._series is None:
            self._series = _read_csv(self.folder / "series.csv")
        return self._series

    @property
    def final(self) -> Dict[str, np.ndarray]:
        """final.csv: every particle at the end (x, y, z, vx, ..., material, kind)."""
        if self._final is None:
            self._final = _read_csv(self.folder / "final.csv")
        return self._final

    @property
    def rasters(self) -> Dict[str, Raster]:
        """The hazard rasters of a 3D field run, by name (``max_depth``, ...)."""
        out = {}
        for name in _RASTERS:
            for ext in ("asc", "tif"):
                path = self.folder / f"{name}.{ext}"
                if path.is_file():
                    out[name] = Raster.read(path)
        return out

    @property
    def report(self) -> Optional[Path]:
        """report.html: the run on one self-contained page (None where the
        run wrote none, as a talus from before it did)."""
        path = self.folder / "report.html"
        return path if path.is_file() else None

    @property
    def animation(self) -> Optional[Path]:
        """animation.gif: the flow at every frame (None where there is none:
        ``output.animation = false`` or ``output.frames = "none"``)."""
        path = self.folder / "animation.gif"
        return path if path.is_file() else None

    def animate(self, quantity: Optional[str] = None, fps: float = 10.0,
                dem: Optional[PathLike] = None) -> Path:
        """Draws ``animation.gif`` again, as ``talus animate`` does
        (``quantity``: "depth", "speed" or "strain"); returns its path."""
        return Path(_talus.animate(os.fspath(self.folder), quantity, fps,
                                   None if dem is None else os.fspath(dem)))

    def write_report(self) -> Path:
        """Writes ``report.html`` again, as ``talus report`` does (after a
        compare, say); returns its path."""
        return Path(_talus.report(os.fspath(self.folder)))

    @property
    def has_checkpoint(self) -> bool:
        return (self.folder / "checkpoint.bin").is_file()

    def resume(self, device: str = "cpu") -> Simulation:
        """The simulation of the folder's checkpoint, stepped on ``device``."""
        return resume(self.folder, device)

    def __repr__(self) -> str:
        return f"talus.Run({str(self.folder)!r}, {self.status})"


def run(case: Union[Case, PathLike], out: PathLike, overrides: Optional[Mapping[str, Any]] = None,
        quiet: bool = True, device: str = "cpu") -> Run:
    """Runs a case as ``talus run`` does, writing every output into ``out``;
    returns the ``Run``. ``device="gpu"`` takes the steps on the GPU, as
    ``talus run --device gpu`` (RuntimeError where there is no adapter or
    the device cannot run the case, before anything is written). Ctrl-C stops it
    at the end of a step (the folder then holds an interrupted run and its
    checkpoint) and raises KeyboardInterrupt. A run that diverges returns its
    Run (status ``diverged``, with a diagnosis)."""
    if not isinstance(case, Case):
        case = Case.load(case, overrides)
    elif overrides:
        raise ValueError("overrides go with a case path; a Case is already loaded")
    _talus.run_case(case._inner, os.fspath(out), quiet, device)
    return Run(out)


def open_run(folder: PathLike) -> Run:
    """Reads any run folder written by the command line or by ``talus.run``."""
    return Run(folder)


def resume(folder: PathLike, device: str = "cpu") -> Simulation:
    """The simulation saved in ``folder/checkpoint.bin``, to step on from
    Python on ``device`` (``"cpu"`` or ``"gpu"``)."""
    return _talus.resume(os.fspath(folder), device)
