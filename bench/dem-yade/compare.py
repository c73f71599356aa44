#!/usr/bin/env python3
"""Compares grainlab's load.csv with YADE's curve (axial_strain, axial_stress) at the common strains.
usage: compare.py GRAINLAB_LOAD_CSV YADE_CSV [MIN_FRACTION]
Rows with stress below MIN_FRACTION (default 0.05) of the largest stress are listed but not counted
(the gap-closing start, where both curves are ~0 and relative errors are meaningless)."""
import csv, sys
g = {round(float(r["axial_strain"]), 6): float(r["axial_stress"]) for r in csv.DictReader(open(sys.argv[1]))}
y = {round(float(r["axial_strain"]), 6): float(r["axial_stress"]) for r in csv.DictReader(open(sys.argv[2]))}
frac = float(sys.argv[3]) if len(sys.argv) > 3 else 0.05
common = sorted(set(g) & set(y))
smax = max(max(abs(g[e]) for e in common), max(abs(y[e]) for e in common))
worst, sum_abs, sum_ref, used = 0.0, 0.0, 0.0, 0
print("strain    grainlab (Pa)     YADE (Pa)   rel. diff")
for e in common:
    d = (g[e] - y[e]) / y[e] if y[e] != 0 else float("nan")
    counted = max(abs(g[e]), abs(y[e])) >= frac * smax
    if counted:
        worst = max(worst, abs(d)); sum_abs += abs(g[e] - y[e]); sum_ref += abs(y[e]); used += 1
    print("%.4f %14.5g %14.5g %10.4f%s" % (e, g[e], y[e], d, "" if counted else "   (not counted)"))
print("rows counted %d of %d; max |rel. diff| %.4f; sum|diff|/sum|YADE| %.4f" % (used, len(common), worst, sum_abs / sum_ref))
