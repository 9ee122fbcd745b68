#!/usr/bin/env python3
"""Where the accuracy benchmark's edge error sits, from its --diagnostics files.

  bench/edge_report.py --scenario S.json --prefix PREFIX --epoch K [--block 40] [--shore 12]

reads PREFIX<K>_edge.csv (every scored truth-edge sample: e, n, distance to the map's edge) and
PREFIX<K>_map.txt (raster header + BEV codes) written by
`icewatch bench accuracy ... --diagnostics PREFIX`, and prints the RMSE of the samples nearer
than --shore metres to the shoreline and of the others, then the blocks (--block metres) that
carry the most squared error with their mean signed error (+ = the map's ice reaches past the
true edge). Only the shoreline is read from the scenario.
"""
import argparse
import json
import math
import sys
from collections import defaultdict


def segment_distance(p, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)
    t = max(0.0, min(1.0, t))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--prefix", required=True)
    ap.add_argument("--epoch", type=int, required=True)
    ap.add_argument("--block", type=float, default=40.0)
    ap.add_argument("--shore", type=float, default=12.0)
    args = ap.parse_args()
    try:
        shore = json.load(open(args.scenario))["reservoir"]
        lines = open(f"{args.prefix}{args.epoch}_edge.csv").read().split("\n")[1:]
        raw = open(f"{args.prefix}{args.epoch}_map.txt", "rb").read()
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"edge_report: {e}")
    samples = [tuple(map(float, l.split(","))) for l in lines if l]
    if not samples:
        sys.exit("edge_report: no edge samples in that epoch")
    nl = raw.index(b"\n")
    rows, cols, cell, e0, n0 = raw[:nl].split()
    rows, cols, cell, e0, n0 = int(rows), int(cols), float(cell), float(e0), float(n0)
    codes = raw[nl + 1:]

    def is_ice(e, n):
        c, r = int((e - e0) / cell), int((n0 - n) / cell)
        return 0 <= r < rows and 0 <= c < cols and codes[r * cols + c] == 3

    def shore_distance(p):
        return min(segment_distance(p, shore[i], shore[(i + 1) % len(shore)])
                   for i in range(len(shore)))

    total = sum(d * d for _, _, d in samples)
    rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v)) if v else 0.0
    near = [d for e, n, d in samples if shore_distance((e, n)) < args.shore]
    far = [d for e, n, d in samples if shore_distance((e, n)) >= args.shore]
    print(f"epoch {args.epoch}: {len(samples)} samples, RMSE {rms([d for *_, d in samples]):.3f} m")
    print(f"  < {args.shore:g} m from the shore: {len(near)} samples, RMSE {rms(near):.3f} m, "
          f"{100 * sum(d * d for d in near) / total:.0f} % of the squared error")
    print(f"  >= {args.shore:g} m: {len(far)} samples, RMSE {rms(far):.3f} m")
    blocks = defaultdict(list)
    for e, n, d in samples:
        key = (math.floor(e / args.block) * args.block, math.floor(n / args.block) * args.block)
        blocks[key].append(d if is_ice(e, n) else -d)
    ranked = sorted(blocks.items(), key=lambda kv: -sum(x * x for x in kv[1]))
    for (be, bn), v in ranked[:8]:
        print(f"  block e {be:+5.0f} n {bn:+5.0f}: {100 * sum(x * x for x in v) / total:5.1f} % "
              f"of the squared error, {len(v)} samples, mean signed {sum(v) / len(v):+.2f} m, "
              f"RMSE {rms(v):.2f} m")


if __name__ == "__main__":
    main()
