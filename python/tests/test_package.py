"""Tests of the Python package against analytic results and the engine's own outputs.

Run: scripts/test-python.sh (builds the package into a fresh virtual environment first).
"""

import math

import numpy as np
import pandas as pd
import pytest

import comminute


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    return comminute.run(out=tmp_path_factory.mktemp("run") / "out")


def test_run_default_scene_returns_a_grinding_curve(default_run):
    x50 = default_run.x50
    assert isinstance(x50, pd.DataFrame)
    assert {"t_s", "x50_um"} <= set(x50.columns)
    assert x50["t_s"].iloc[0] == 0.0
    assert x50["t_s"].iloc[-1] == pytest.approx(3600.0)
    # The default product starts at the scene's x50 of 2.0 um; the PBE's discretisation on a
    # grid of ratio 1.19 in volume puts the lognormal's median within 0.5 % of it.
    assert x50["x50_um"].iloc[0] == pytest.approx(2.0, rel=5e-3)
    # Breakage only: the median never grows, and it falls over the hour.
    assert (np.diff(x50["x50_um"].to_numpy()) <= 1e-12).all()
    assert x50["x50_um"].iloc[-1] < 0.99 * x50["x50_um"].iloc[0]


def test_run_result_frames_agree_with_each_other(default_run):
    # The x50 curve read from x50.csv is the one summary.json reports, row for row.
    summary_x50 = [row["x50_um"] for row in default_run.summary["x50_um"]]
    assert default_run.x50["x50_um"].to_numpy() == pytest.approx(summary_x50, rel=1e-12)
    # The PSD's mass fractions sum to one at every output time (mass is conserved by the
    # fixed-pivot scheme to round-off).
    sums = default_run.psd.groupby("t_s")["mass_fraction"].sum()
    assert sums.to_numpy() == pytest.approx(1.0, abs=1e-9)
    se = default_run.stress_energy
    assert list(se.columns[:3]) == ["e_lo_j", "e_hi_j", "count"]
    assert (se["e_hi_j"] > se["e_lo_j"]).all()
    assert default_run.report.is_file()


def test_second_run_comes_from_the_cache(default_run):
    again = comminute.run(out=default_run.out)
    times = again.stage_times.set_index("stage")["cached_in_this_run"]
    assert times.astype(str).str.lower().eq("true").all()
    assert again.x50.equals(default_run.x50)


def test_aggregate_obeys_the_fractal_law():
    n, df, kf, a = 200, 1.8, 1.3, 1e-7
    agg = comminute.aggregate(df=df, kf=kf, n=n, seed=3)
    assert list(agg.columns) == ["x_m", "y_m", "z_m", "r_m"]
    arr = agg.to_numpy()
    assert arr.shape == (n, 4)
    assert np.allclose(arr[:, 3], a)
    xyz = arr[:, :3]
    # Centre of mass at the origin (to round-off of a few primary radii's worth of sums).
    assert np.abs(xyz.mean(axis=0)).max() < 1e-12 * a * n
    # The generator places the last primary so that the point-mass gyration radius is the
    # fractal law's N = kf (Rg/a)^Df exactly (to round-off).
    rg = math.sqrt((xyz**2).sum(axis=1).mean())
    assert rg / a == pytest.approx((n / kf) ** (1 / df), rel=1e-9)
    # No two primaries overlap (point contacts: centre distance >= 2a less round-off).
    d = np.linalg.norm(xyz[:, None, :] - xyz[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 2 * a * (1 - 1e-9)


def test_aggregate_is_deterministic_per_seed():
    a = comminute.aggregate(df=2.2, kf=1.3, n=64, seed=7)
    b = comminute.aggregate(df=2.2, kf=1.3, n=64, seed=7)
    c = comminute.aggregate(df=2.2, kf=1.3, n=64, seed=8)
    assert a.equals(b)
    assert not a.equals(c)


def test_aggregate_bad_input_names_the_parameter():
    with pytest.raises(comminute.ComminuteError) as e:
        comminute.aggregate(df=3.5, kf=1.3, n=64)
    assert e.value.exit_status == 2
    assert "df" in str(e.value).lower()


def test_tables_interpolate_like_the_engine():
    t = comminute.tables.load()
    axes = t.axes("fracture").set_index("axis")
    lo, hi = axes.loc["stress_energy", ["lo", "hi"]]
    e = np.geomspace(lo, hi, 25)
    p = t.p_b(e, 64, 2.2, 1e7)
    assert p.shape == e.shape
    assert ((p >= 0) & (p <= 1)).all()
    assert (np.diff(p) >= -1e-12).all()  # a CDF in stress energy
    # The 50 % energy is where the curve crosses 1/2.
    e50 = t.e50_j(64, 2.2, 1e7)
    assert lo < e50 < hi
    assert t.p_b(e50, 64, 2.2, 1e7) == pytest.approx(0.5, abs=1e-6)
    # Broadcasting: a column of sizes against a row of energies.
    grid = t.p_b(e[None, :], np.array([[64.0], [256.0]]), 2.2, 1e7)
    assert grid.shape == (2, e.size)
    assert grid[0] == pytest.approx(p)


def test_tables_outside_the_axes():
    t = comminute.tables.load()
    lo = t.axes("fracture").set_index("axis").loc["stress_energy", "lo"]
    with pytest.raises(comminute.ComminuteError) as e:
        t.p_b(lo / 10, 64, 2.2, 1e7)
    assert e.value.exit_status == 2
    assert "stress_energy" in str(e.value)
    assert t.p_b(lo / 10, 64, 2.2, 1e7, outside="clamp") == t.p_b(lo, 64, 2.2, 1e7)
    with pytest.raises(comminute.ComminuteError):
        t.p_b(lo, 64, 2.2, 1e7, outside="nearest")


def test_capture_and_drag_tables():
    t = comminute.tables.load()
    cap = t.axes("capture").set_index("axis")
    mid = {a: math.sqrt(r.lo * r.hi) if r.lo > 0 else 0.5 * (r.lo + r.hi) for a, r in cap.iterrows()}
    p = t.p_s(*[mid[a] for a in cap.index])
    # The default table has the sliding axis; P_S counts the stressed aggregates over those in
    # the active volume (about 0.07 for aggregates that follow the fluid).
    assert list(cap.index)[-1] == "sliding_ratio"
    assert 0.0 <= p <= 1.0
    assert t.p_s(*[mid[a] for a in cap.index][:5]) == pytest.approx(
        t.p_s(*[mid[a] for a in cap.index][:5], sliding_ratio=0.0)
    )
    drag = t.axes("drag").set_index("axis")
    rh = t.rh_over_rg(drag.loc["df", "lo"], drag.loc["n_primaries", "lo"])
    # Rh/Rg of fractal aggregates lies between the open-chain and compact limits.
    assert 0.5 < rh < 1.5


def test_pbe_against_the_analytic_solution(tmp_path):
    # S = x, b = 2/y (binary uniform), n0 = exp(-x): the number of particles is 1 + t
    # (Ziff & McGrady 1985) and the mass stays 1. Fixed pivot with ratio 2^(1/4) and
    # tolerance 1e-4: the number within 1e-4 relative.
    res = comminute.pbe([0, 1, 2, 5], out=tmp_path / "pbe")
    m = res.moments
    assert m["m0"].to_numpy() == pytest.approx(1 + m["t_s"].to_numpy(), rel=1e-4)
    assert m["m1"].to_numpy() == pytest.approx(1.0, rel=1e-9)


def test_errors_are_comminute_errors(tmp_path):
    with pytest.raises(comminute.ComminuteError) as e:
        comminute.run(scene=tmp_path / "missing.toml", out=tmp_path / "o")
    assert e.value.exit_status == 2
    assert "missing.toml" in str(e.value)
    with pytest.raises(comminute.ComminuteError) as e:
        comminute.cli("mill", "--no-such-flag")
    assert e.value.exit_status == 2
    with pytest.raises(comminute.ComminuteError) as e:
        comminute.write_scene(tmp_path / "bad.toml", material__bond_strength_pa="strong")
    assert e.value.exit_status == 2
    assert not (tmp_path / "bad.toml").exists()
