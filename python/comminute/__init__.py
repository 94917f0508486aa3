"""comminute: multiscale simulation of wet fine grinding in stirred media mills, from Python.

The package drives the same engine as the ``comminute`` command (a Rust extension module, so a
run here gives the numbers the command gives) and hands its results back as pandas DataFrames
with the unit in every column name:

- :func:`run` -- the whole chain for a scene (tables -> mill -> rates -> population balance),
  returning the grinding curve ``x50`` (``t_s``, ``x50_um``), the PSD, the rates and the
  mill's stress energies;
- :func:`aggregate` -- one fractal aggregate's primaries (``x_m, y_m, z_m, r_m``);
- :func:`mill`, :func:`pbe` -- one stage on its own;
- :func:`tables.load` -- a material's fracture, capture and drag tables, interpolated as the
  mill's rates interpolate them;
- :func:`write_scene` -- a copy of a scene with some keys changed, runnable from anywhere;
- :func:`cli` -- any other ``comminute`` command, by its words.

Errors a user can cause raise :class:`ComminuteError` (``.exit_status`` 2) with the message the
command would print.
"""

from ._core import __version__
from ._errors import ComminuteError
from ._run import (
    MillResult,
    PbeResult,
    RunResult,
    aggregate,
    cli,
    mill,
    pbe,
    run,
    write_scene,
)
from . import tables

__all__ = [
    "ComminuteError",
    "MillResult",
    "PbeResult",
    "RunResult",
    "__version__",
    "aggregate",
    "cli",
    "mill",
    "pbe",
    "run",
    "tables",
    "write_scene",
]
