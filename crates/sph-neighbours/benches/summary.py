#!/usr/bin/env python3
"""Table of ns/particle from the criterion results of benches/neighbours.rs.

Usage: summary.py CRITERION_HOME   (the directory the bench wrote, e.g. /tmp/criterion-neighbours)

Prints the median time per iteration divided by the particle count, for build, traverse and
both, per dimension and size, and the per-particle cost ratio largest/smallest size.
"""
import json
import os
import sys

KINDS = ("build", "traverse", "both")


def main(home):
    rows = {}
    for dim in ("2d", "3d"):
        for kind in KINDS:
            kind_dir = os.path.join(home, f"neighbours_{dim}", kind)
            if not os.path.isdir(kind_dir):
                continue
            for n in os.listdir(kind_dir):
                path = os.path.join(kind_dir, n, "new", "estimates.json")
                if n.isdigit() and os.path.exists(path):
                    with open(path) as f:
                        median_ns = json.load(f)["median"]["point_estimate"]
                    rows.setdefault((dim, int(n)), {})[kind] = median_ns / int(n)
    print("| D | particles | build ns/particle | traverse ns/particle | both ns/particle |")
    print("|---|---|---|---|---|")
    for dim, n in sorted(rows):
        r = rows[(dim, n)]
        cells = " | ".join(f"{r[k]:.1f}" if k in r else "-" for k in KINDS)
        print(f"| {dim[0]} | {n} | {cells} |")
    print()
    for dim in ("2d", "3d"):
        sizes = sorted(n for d, n in rows if d == dim)
        if len(sizes) >= 2:
            small, large = rows[(dim, sizes[0])], rows[(dim, sizes[-1])]
            ratios = ", ".join(
                f"{k} {large[k] / small[k]:.2f}" for k in KINDS if k in small and k in large
            )
            print(f"{dim}: ns/particle at {sizes[-1]} / at {sizes[0]}: {ratios}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
