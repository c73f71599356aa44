#!/usr/bin/env python3
"""Summarises the fragment patterns of `grainlab weibull --crush` strengths.csv files (one per packing)."""
import csv, sys
names = {0: "intact", 1: "axial_split", 2: "shedding", 3: "other"}
for path in sys.argv[1:]:
    rows = list(csv.DictReader(open(path)))
    print(path)
    print("  %-4s %7s %6s %9s %9s %8s %8s %7s %s" % ("#", "spheres", "F(N)", "fragments", "largest", "split(d)", "detached", "shell", "pattern"))
    for k, r in enumerate(rows):
        print("  %-4d %7d %6.2f %9d %9.3f %8.1f %8d %7.2f %s" % (
            k, int(float(r["spheres"])), float(r["failure_force"]), int(float(r["fragments"])), float(r["largest_fraction"]),
            float(r["split_angle"]), int(float(r["detached_spheres"])), float(r["detached_shell_fraction"]),
            names[int(float(r["pattern"]))]))
    counts = {}
    for r in rows:
        counts[names[int(float(r["pattern"]))]] = counts.get(names[int(float(r["pattern"]))], 0) + 1
    n = len(rows)
    print("  patterns:", ", ".join("%s %d/%d" % (k, v, n) for k, v in sorted(counts.items())),
          "| mean largest fraction %.3f, mean split angle %.1f deg" % (
              sum(float(r["largest_fraction"]) for r in rows) / n, sum(float(r["split_angle"]) for r in rows) / n))
