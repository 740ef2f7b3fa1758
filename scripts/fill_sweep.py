#!/usr/bin/python3
"""Readability against the final calligram's figure: sweep Stage 2's fill
over the quality set and plot Tesseract
accuracy against the final calligram's median IoU with the prompt's
silhouette, with its coverage of the occupancy and top-5 rank beside each
point (the curve `stage2.fill`'s default is chosen from).

    scripts/fill_sweep.py --out fill-sweep             # runs every point, then plots
    scripts/fill_sweep.py --out fill-sweep --plot-only
    scripts/fill_sweep.py --out old --points 2026-12-17  # the first sweep's points

Each point is one `scripts/eval.py` run in `OUT/<name>`; the plot is
`OUT/fill-tradeoff.png`, the table `OUT/fill-tradeoff.md`.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sweep import FIGURE_COLUMNS, chart, dot, dot_boxes, figure_cells, free_y, label_width, run_points  # noqa: E402

# The points of each sweep: the first one (2026-12-17, seed 0, default
# fill-0.5) and the one since the gaps narrow beyond the centred fill
# (2026-12-24, seeds 0-2, default fill-0.6).
SWEEPS = {
    "2026-12-17": (
        [
            ("fill-0", ["stage2.fill=0"]),
            ("fill-0.5", ["stage2.fill=0.5"]),
            ("fill-0.55", ["stage2.fill=0.55"]),
            ("fill-0.625", ["stage2.fill=0.625"]),
            ("fill-0.75", ["stage2.fill=0.75"]),
            ("fill-1", ["stage2.fill=1"]),
        ],
        "0",
        "fill-0.5",
    ),
    "now": (
        [
            ("fill-0", ["stage2.fill=0"]),
            ("fill-0.6", ["stage2.fill=0.6"]),
            ("fill-0.75", ["stage2.fill=0.75"]),
            ("fill-0.85", ["stage2.fill=0.85"]),
            ("fill-1", ["stage2.fill=1"]),
        ],
        "0,1,2",
        "fill-0.6",
    ),
}


def plot(rows, out, x_range=(0.0, 0.9), y_range=(0.3, 0.8)):
    img, d, at = chart(
        x_range,
        y_range,
        (0.55, "final IoU 0.55"),
        (0.55, "55 % goal"),
        "median IoU of the final calligram (seen at 96 px) with the prompt's silhouette",
        "per-letter Tesseract accuracy (case-insensitive)",
        x_ticks=10,
        y_ticks=6,
        size=(820, 540),
    )
    pts = [r for r in rows if r.get("calligram_iou_median") is not None]
    xy = [at(r["calligram_iou_median"], r["tesseract_accuracy"]) for r in pts]
    taken = dot_boxes(xy)
    for r, (px, py) in zip(pts, xy):
        label = f"{r['name']}  cov {r['calligram_coverage_median']:.2f}"
        shown = label + (" (default)" if r.get("default") else "")
        # A label runs clear of the other labels and dots, stepping down.
        y = free_y(taken, px + 8, px + 8 + label_width(shown), py - 6)
        dot(d, at, r["calligram_iou_median"], r["tesseract_accuracy"], label, r.get("default"), y - (py - 6))
    img.save(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--points", choices=sorted(SWEEPS), default="now", help="which sweep's points")
    ap.add_argument("--seeds", help="the sweep's seeds unless given")
    ap.add_argument("--default", help="the point the defaults sit on, the sweep's unless given")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    points, seeds, default = SWEEPS[args.points]
    rows = run_points(points, args.out, args.seeds or seeds, args.default or default, args.plot_only)
    lines = [f"| point | settings | {FIGURE_COLUMNS} |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['settings']} | {figure_cells(r)} |")
    (args.out / "fill-tradeoff.md").write_text("\n".join(lines) + "\n")
    # The sweep since 2026-12-24 lies in a corner of the first one's axes.
    ranges = {"now": ((0.5, 0.7), (0.5, 0.75))}.get(args.points, ((0.0, 0.9), (0.3, 0.8)))
    plot(rows, args.out / "fill-tradeoff.png", *ranges)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
