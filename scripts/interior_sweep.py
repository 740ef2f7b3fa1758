#!/usr/bin/python3
"""Letters read in place against the final calligram's figure: sweep Stage 1's
interior term (`stage1.lambda_inside`, which keeps each letter's ink out of the
other letters' convex hulls) over the quality set, three seeds, and plot
Tesseract's reading of each letter in its box of the calligram (neighbours'
ink included) against the share of final calligrams whose prompt is among the
five best shape matches of the silhouette library (`telligram figure-rank`,
which the product does not optimise). Each point's label gives the reading of
the letters' own crops and the final IoU too. The curve `lambda_inside`'s
default is chosen from.

    scripts/interior_sweep.py --out interior-sweep            # runs every point, then plots
    scripts/interior_sweep.py --out interior-sweep --plot-only
    scripts/interior_sweep.py --out interior-sweep --binary /tmp/telligram

Each point is one `scripts/eval.py` run in `OUT/<name>`; the plot is
`OUT/interior-tradeoff.png`, the table `OUT/interior-tradeoff.md`.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sweep import FIGURE_COLUMNS, chart, dot_boxes, figure_cells, free_y, label_width, run_points  # noqa: E402

WEIGHTS = ["0", "5", "8", "12", "20", "40"]
DEFAULT = "inside-12"
COLOUR = (30, 80, 180)


def plot(rows, out):
    img, d, at = chart(
        (0.5, 0.9),
        (0.1, 0.4),
        (0.61, "61 %: the final top-5 before the readability work"),
        (0.1, ""),
        "share of final calligrams whose prompt is a top-5 shape match (telligram figure-rank)",
        "Tesseract, each letter read in place (its box of the calligram)",
        x_ticks=9,
        y_ticks=7,
        size=(860, 560),
    )
    pts = [r for r in rows if r.get("calligram_top5") is not None]
    xy = [at(r["calligram_top5"], r["tesseract_in_context"]) for r in pts]
    if len(xy) > 1:
        d.line(xy, fill=COLOUR, width=2)
    taken = dot_boxes(xy)
    for r, (px, py) in zip(pts, xy):
        big = 7 if r["default"] else 5
        d.ellipse([px - big, py - big, px + big, py + big], fill=COLOUR)
        lam = r["name"].rsplit("-", 1)[1]
        label = (
            f"{lam}{' (default)' if r['default'] else ''}: own {r['tesseract_accuracy'] * 100:.0f} %, "
            f"final IoU {r['calligram_iou_median']:.2f}"
        )
        # A label runs clear of the other labels and dots, stepping down.
        d.text((px + 9, free_y(taken, px + 9, px + 9 + label_width(label), py - 6)), label, fill=COLOUR)
    img.save(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--binary", help="the telligram binary eval.py runs (default: its own)")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    extra = [f"--binary={args.binary}"] if args.binary else []
    points = [(f"inside-{w}", [f"stage1.lambda_inside={w}"] + extra) for w in WEIGHTS]
    rows = run_points(points, args.out, args.seeds, DEFAULT, args.plot_only)
    lines = [f"| `lambda_inside` | {FIGURE_COLUMNS} |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lam = r["name"].rsplit("-", 1)[1]
        lines.append(f"| {lam}{' (default)' if r['default'] else ''} | {figure_cells(r)} |")
    (args.out / "interior-tradeoff.md").write_text("\n".join(lines) + "\n")
    plot(rows, args.out / "interior-tradeoff.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
