#!/usr/bin/env python3
"""Where the breakage rate of a `comminute run` comes from (Python 3, standard library only).

    scripts/rate_shares.py RUN_DIR [T_S]

Reads RUN_DIR/stages/rates/terms.csv (every term f V_act P_S <P_B> / V_susp of every class) and
RUN_DIR/psd.csv (mass fractions per class and output time) and prints, weighting each class's
terms by its mass fraction at time T_S (default: the first output time), as the run's
rate_share_outside_tables does:
- the share of the rate from outside the tables, from contacts slower than SLOW_M_S, and per
  contact kind;
- for the classes that carry most of the rate, the share of their rate from contacts with
  0.05 <= <P_B> <= 0.95, and that share over all classes.
"""
import collections
import csv
import sys

SLOW_M_S = 0.01  # the compression table's lowest closure speed (data/tables/default.toml)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    run = sys.argv[1]
    terms = list(csv.DictReader(open(f"{run}/stages/rates/terms.csv")))
    psd = list(csv.DictReader(open(f"{run}/psd.csv")))
    times = sorted({float(r["t_s"]) for r in psd})
    t = float(sys.argv[2]) if len(sys.argv) > 2 else times[0]
    w = {int(r["class"]): float(r["mass_fraction"]) for r in psd if float(r["t_s"]) == t}
    total = outside = slow = mid_pb = 0.0
    kinds = collections.defaultdict(float)
    classes = collections.defaultdict(lambda: [0.0, 0.0, 0.0])  # rate, mid P_B, d_um
    for r in terms:
        c = int(r["class"])
        rate = float(r["rate_per_s"])
        x = w.get(c, 0.0) * rate
        total += x
        outside += w.get(c, 0.0) * float(r["rate_outside_tables_per_s"])
        kinds[r["contact"]] += x
        if float(r["velocity_m_s"]) < SLOW_M_S:
            slow += x
        mid = 0.05 <= float(r["p_b"]) <= 0.95
        if mid:
            mid_pb += x
        classes[c][0] += rate
        classes[c][1] += rate if mid else 0.0
        classes[c][2] = float(r["d_um"])
    print(f"t = {t} s, mass-weighted rate of all classes")
    print(f"share from outside the tables: {outside / total:.4f}")
    print(f"share from contacts slower than {SLOW_M_S} m/s: {slow / total:.4f}")
    for k, v in sorted(kinds.items()):
        print(f"share from {k}: {v / total:.4f}")
    print(f"share from contacts with 0.05 <= <P_B> <= 0.95: {mid_pb / total:.4f}")
    top = sorted(classes.items(), key=lambda kv: -w.get(kv[0], 0.0) * kv[1][0])[:6]
    print("classes that carry most of the rate:")
    for c, (rate, mid, d) in top:
        print(
            f"  class {c} (d {d:.3f} um): {w.get(c, 0.0) * rate / total:.3f} of the rate, "
            f"{mid / rate:.3f} of its own rate from 0.05 <= <P_B> <= 0.95"
        )


if __name__ == "__main__":
    main()
