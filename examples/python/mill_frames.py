"""A mill run's ParaView frames opened with pyvista from the .pvd time index, drawn as a
cut-away (the near half of the bed removed to show the stirrer at its angle) into a PNG.

    pip install ".[vtk]"
    python examples/python/mill_frames.py OUT.png      # runs the default mill with frames

Reads `vtk/mill.pvd` of a `comminute mill --vtk-every N` run (the package's `mill(...,
vtk_every=N)`): beads with id, radius_m, velocity_m_s, angular_velocity_rad_s, force_n and
stress_energy_since_last_frame_j; the stirrer mesh; the chamber.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
import pyvista as pv

import comminute


def main(png: str) -> None:
    scene = comminute.tables.default_dir().parent.parent / "scenes" / "default_mill.toml"
    run = comminute.mill(scene, Path(tempfile.mkdtemp()) / "mill", vtk_every=1000)
    reader = pv.get_reader(str(run.vtk))
    t = reader.time_values[-1]
    reader.set_active_time_value(t)
    beads, stirrer, chamber = reader.read()
    beads["speed_m_s"] = np.linalg.norm(beads["velocity_m_s"], axis=1)
    far = beads.extract_points(beads.points[:, 1] > 0.0, adjacent_cells=False)
    spheres = far.glyph(
        scale="radius_m", factor=2.0, orient=False, geom=pv.Sphere(theta_resolution=14, phi_resolution=14)
    )
    p = pv.Plotter(off_screen=True, window_size=(1100, 800))
    p.add_mesh(
        spheres,
        scalars="speed_m_s",
        cmap="viridis",
        scalar_bar_args={"title": "bead speed (m/s)", "fmt": "%.2f"},
    )
    p.add_mesh(stirrer, color="silver", smooth_shading=True)
    p.add_mesh(chamber, color="white", opacity=0.12)
    p.add_text(
        f"default mill at t = {t:.3f} s: far half of the beads (by speed), stirrer at its angle",
        font_size=10,
    )
    p.camera_position = [(0.0, -0.11, 0.06), (0.0, 0.0, 0.014), (0.0, 0.0, 1.0)]
    p.screenshot(png)
    print(f"{png}: {len(reader.time_values)} frames, {beads.n_points} beads, arrays {beads.array_names}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "mill_frames.png")
