"""The commands as Python functions: each runs the engine in-process and reads what it wrote."""

from __future__ import annotations

import functools
import json
import os
import tempfile
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import _core
from ._errors import translated

PathLike = Union[str, os.PathLike]


def _words(threads: Optional[int], quiet: bool, yes: bool) -> list:
    w = []
    if quiet:
        w.append("--quiet")
    if threads is not None:
        w += ["--threads", str(int(threads))]
    if yes:
        w.append("--yes")
    return w


@translated
def cli(*words, threads: Optional[int] = None, quiet: bool = False, yes: bool = False) -> None:
    """Runs one ``comminute`` command by its words, e.g.
    ``cli("fracture", "--df", "2.2", ..., "--out", "out/f")``; ``threads``, ``quiet`` and
    ``yes`` are the global flags of the same names."""
    _core.cli(_words(threads, quiet, yes) + [str(w) for w in words])


def _out_dir(out: Optional[PathLike], prefix: str) -> Path:
    if out is None:
        return Path(tempfile.mkdtemp(prefix=f"comminute-{prefix}-"))
    return Path(out)


def _csv(path: Path) -> pd.DataFrame:
    return pd.read_csv(path)


class _Outputs:
    """Files of one output directory, read on first use."""

    def __init__(self, out: Path):
        self.out = Path(out)

    def _frame(self, name: str) -> pd.DataFrame:
        return _csv(self.out / name)

    def _json(self, name: str) -> dict:
        with open(self.out / name, encoding="utf-8") as f:
            return json.load(f)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(out={str(self.out)!r})"


class RunResult(_Outputs):
    """What :func:`run` produced in ``out``: DataFrames of the grinding curve, the PSD, the
    breakage rates and the mill's stress energies, and the summary."""

    @functools.cached_property
    def x50(self) -> pd.DataFrame:
        """Grinding curve: ``t_s, x10_um, x50_um, x90_um, specific_energy_kj_kg``."""
        return self._frame("x50.csv")

    @functools.cached_property
    def psd(self) -> pd.DataFrame:
        """PSD at every output time: ``t_s, class, d_um, mass_fraction, Q3, q3_per_ln_d``."""
        return self._frame("psd.csv")

    @functools.cached_property
    def rates(self) -> pd.DataFrame:
        """Selection rate per size class: ``class, x_m3, d_um, rate_per_s,
        rate_outside_tables_per_s``."""
        return self._frame("rates.csv")

    @functools.cached_property
    def stress_energy(self) -> pd.DataFrame:
        """The mill's bead-contact stress energies: ``e_lo_j, e_hi_j, count, rate_per_s``."""
        return self._frame("stress_energy.csv")

    @functools.cached_property
    def stage_times(self) -> pd.DataFrame:
        """Seconds per stage and whether it came from the cache."""
        return self._frame("stage_times.csv")

    @functools.cached_property
    def summary(self) -> dict:
        """``summary.json``: the mill's figures, warnings, the share of the rate outside the
        tables."""
        return self._json("summary.json")

    @property
    def report(self) -> Path:
        """The HTML report."""
        return self.out / "report.html"


class MillResult(_Outputs):
    """What :func:`mill` produced in ``out``."""

    @functools.cached_property
    def summary(self) -> dict:
        """``summary.json``: collisions, stress energies, torques, power, timing."""
        return self._json("summary.json")

    @functools.cached_property
    def stress_energy(self) -> pd.DataFrame:
        """Bead-bead stress energy histogram: ``e_lo_j, e_hi_j, count, rate_per_s``."""
        return self._frame("stress_energy.csv")

    @functools.cached_property
    def wall_stress_energy(self) -> pd.DataFrame:
        """Bead-stirrer and bead-chamber stress energy histograms."""
        return self._frame("wall_stress_energy.csv")

    @functools.cached_property
    def timeseries(self) -> pd.DataFrame:
        """Kinetic energies, torques, power against ``t_s``."""
        return self._frame("timeseries.csv")

    @functools.cached_property
    def radial_profile(self) -> pd.DataFrame:
        """Bead velocities and solid fraction per annulus."""
        return self._frame("radial_profile.csv")

    @functools.cached_property
    def axial_profile(self) -> pd.DataFrame:
        """Bead velocities and solid fraction per slab."""
        return self._frame("axial_profile.csv")

    @property
    def vtk(self) -> Optional[Path]:
        """The ParaView time index ``vtk/mill.pvd`` when frames were asked for, else None."""
        p = self.out / "vtk" / "mill.pvd"
        return p if p.is_file() else None


class PbeResult(_Outputs):
    """What :func:`pbe` produced in ``out``."""

    @functools.cached_property
    def psd(self) -> pd.DataFrame:
        """The PSD at every output time."""
        return self._frame("psd.csv")

    @functools.cached_property
    def moments(self) -> pd.DataFrame:
        """Moments and characteristic sizes at every output time."""
        return self._frame("moments.csv")

    @functools.cached_property
    def summary(self) -> dict:
        """``summary.json``."""
        return self._json("summary.json")


def run(
    scene: Optional[PathLike] = None,
    out: Optional[PathLike] = None,
    *,
    force: bool = False,
    build_tables: bool = False,
    threads: Optional[int] = None,
    quiet: bool = True,
) -> RunResult:
    """The whole chain for ``scene`` (a scene TOML file; None: the embedded default), into
    ``out`` (a new temporary folder when None; stages are cached there, so a second run with an
    unchanged scene is quick). Returns the results as DataFrames."""
    o = _out_dir(out, "run")
    words = ["run"]
    if scene is not None:
        words.append(str(scene))
    words += ["--out", str(o)]
    if force:
        words.append("--force")
    if build_tables:
        words.append("--build-tables")
    cli(*words, threads=threads, quiet=quiet)
    return RunResult(o)


def mill(
    scene: PathLike,
    out: Optional[PathLike] = None,
    *,
    tip_speed_m_s: Optional[float] = None,
    duration_s: Optional[float] = None,
    vtk_every: Optional[int] = None,
    threads: Optional[int] = None,
    quiet: bool = True,
) -> MillResult:
    """The macro DEM of a mill scene (a ``comminute mill`` TOML file) into ``out``; with
    ``vtk_every`` it also writes ParaView frames (``out/vtk/mill.pvd``)."""
    o = _out_dir(out, "mill")
    words = ["mill", str(scene), "--out", str(o)]
    if tip_speed_m_s is not None:
        words += ["--tip-speed", repr(float(tip_speed_m_s))]
    if duration_s is not None:
        words += ["--duration", repr(float(duration_s))]
    if vtk_every is not None:
        words += ["--vtk-every", str(int(vtk_every))]
    cli(*words, threads=threads, quiet=quiet)
    return MillResult(o)


def pbe(
    times_s: Sequence[float],
    out: Optional[PathLike] = None,
    *,
    rate: str = "power:k=1,a=1",
    breakage: str = "binary-uniform",
    initial: str = "exp",
    threads: Optional[int] = None,
    quiet: bool = True,
    **options,
) -> PbeResult:
    """A population balance of breakage with analytic kernels (the ``comminute pbe`` flags;
    further options by their flag names with underscores, e.g. ``grid_ratio=1.19``,
    ``scheme="cell-average"``, ``specific_power=...``)."""
    o = _out_dir(out, "pbe")
    words = [
        "pbe",
        "--times",
        ",".join(repr(float(t)) for t in times_s),
        "--rate",
        rate,
        "--breakage",
        breakage,
        "--initial",
        initial,
        "--out",
        str(o),
    ]
    for k, v in options.items():
        words += ["--" + k.replace("_", "-"), str(v)]
    cli(*words, threads=threads, quiet=quiet)
    return PbeResult(o)


@translated
def aggregate(
    df: float,
    kf: float,
    n: int,
    seed: int = 1,
    *,
    index: int = 0,
    radius_m: float = 1e-7,
    sigma_g: float = 1.0,
    overlap: float = 0.0,
) -> pd.DataFrame:
    """One fractal aggregate of ``n`` primaries with fractal dimension ``df`` and prefactor
    ``kf``: a DataFrame of ``x_m, y_m, z_m, r_m`` (metres, centre of mass at the origin);
    ``.to_numpy()`` gives the (n, 4) array. ``seed`` and ``index`` pick the random stream, as
    ``comminute aggregate --seed`` and the aggregate's place in its ensemble do."""
    rows = _core.aggregate(
        float(df),
        float(kf),
        int(n),
        int(seed),
        int(index),
        float(radius_m),
        float(sigma_g),
        float(overlap),
    )
    return pd.DataFrame(np.asarray(rows, dtype=float).reshape(-1, 4), columns=["x_m", "y_m", "z_m", "r_m"])


@translated
def write_scene(path: PathLike, base: Optional[PathLike] = None, **overrides) -> Path:
    """Writes a scene file at ``path``: ``base`` (default: the embedded default scene) with its
    relative paths made absolute and the keys given as ``section__key=value`` changed, e.g.
    ``write_scene("strong.toml", material__bond_strength_pa=2e7)``. The scene is checked as
    ``comminute run`` checks it before anything is written."""
    pairs = [(k.replace("__", "."), v) for k, v in overrides.items()]
    return Path(_core.write_scene(str(path), None if base is None else str(base), pairs))

