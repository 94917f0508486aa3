"""A material's property tables, read and interpolated by the engine's own code.

``load(dir)`` returns a :class:`Tables` whose methods take scalars or numpy arrays (broadcast
against each other) and return floats or arrays of the same shape. Outside a table's axes,
``outside="error"`` (the default) raises :class:`comminute.ComminuteError` naming the table, the
axis and the value; ``"clamp"`` uses the edge value; ``"extrapolate"`` the fitted function.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional, Union

import numpy as np
import pandas as pd

from . import _core
from ._errors import translated

__all__ = ["Tables", "default_dir", "load"]


def default_dir() -> Path:
    """The shipped default material's tables (``data/tables/default``)."""
    return Path(_core.default_tables_dir()).resolve()


@translated
def load(dir: Optional[Union[str, os.PathLike]] = None) -> "Tables":
    """Reads the tables in ``dir`` (``fracture``, ``capture`` and, when present, ``drag``);
    None: the shipped default material's."""
    d = default_dir() if dir is None else Path(dir)
    return Tables(_core.Tables(str(d)))


def _broadcast(fn, args, outside):
    arrays = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in args])
    shape = arrays[0].shape
    flat = [a.ravel().tolist() for a in arrays]
    out = np.asarray(fn(*flat, outside), dtype=float).reshape(shape)
    return float(out) if out.ndim == 0 else out


class Tables:
    """The fracture, capture and drag functions of one table directory."""

    def __init__(self, core):
        self._t = core

    def __repr__(self) -> str:
        return f"Tables({str(self.dir)!r})"

    @property
    def dir(self) -> Path:
        """The directory read."""
        return Path(self._t.dir)

    @property
    def primary_radius_m(self) -> float:
        """Primary radius of the fracture table's aggregates (m)."""
        return self._t.primary_radius_m

    @translated
    def axes(self, table: str) -> pd.DataFrame:
        """The axes of ``table`` ("fracture", "capture", "drag"): one row per axis with its
        name, unit, range and node count."""
        rows = [
            {"axis": a, "unit": u, "lo": p[0], "hi": p[-1], "nodes": len(p)}
            for a, u, p in self._t.axes(table)
        ]
        return pd.DataFrame(rows)

    def frame(self, name: str) -> pd.DataFrame:
        """A table's CSV (``fracture``, ``capture``, ``drag``, ``fragments``, ...) as written."""
        return pd.read_csv(self.dir / f"{name}.csv")

    @translated
    def p_b(self, stress_energy_j, n_primaries, df, bond_strength_pa, outside: str = "error"):
        """Breakage probability at stress energy ``stress_energy_j`` (J) of an aggregate of
        ``n_primaries`` primaries, fractal dimension ``df`` and bond strength
        ``bond_strength_pa`` (Pa)."""
        return _broadcast(self._t.p_b, (stress_energy_j, n_primaries, df, bond_strength_pa), outside)

    @translated
    def e50_j(self, n_primaries, df, bond_strength_pa, outside: str = "error"):
        """Stress energy of 50 % breakage (J); NaN where the curve does not reach 1/2."""
        return _broadcast(self._t.e50_j, (n_primaries, df, bond_strength_pa), outside)

    @translated
    def p_s(
        self,
        velocity_m_s,
        bead_diameter_m,
        size_m,
        df,
        viscosity_pa_s,
        sliding_ratio=0.0,
        outside: str = "error",
    ):
        """Capture probability between two beads of diameter ``bead_diameter_m`` approaching
        at the normal speed ``velocity_m_s``, for an aggregate of size ``size_m`` and fractal
        dimension ``df`` in a fluid of viscosity ``viscosity_pa_s``, the bead surfaces sliding
        at ``sliding_ratio`` times the normal speed (ignored by a head-on table)."""
        return _broadcast(
            self._t.p_s,
            (velocity_m_s, bead_diameter_m, size_m, df, viscosity_pa_s, sliding_ratio),
            outside,
        )

    @translated
    def rh_over_rg(self, df, n_primaries, outside: str = "error"):
        """Hydrodynamic over gyration radius at fractal dimension ``df`` and ``n_primaries``."""
        return _broadcast(self._t.rh_over_rg, (df, n_primaries), outside)
