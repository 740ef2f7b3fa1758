#!/usr/bin/python3
"""Letters read in place against the final calligram's figure: sweep Stage 1's
clearance term (`stage1.lambda_clear`, which keeps each letter's strokes off
its neighbours) over the quality set, at the defaults and at the Legible
preset's fill and weight, and plot Tesseract's reading of each letter in its
box of the calligram (neighbours' ink included) against the final
calligram's median IoU with the prompt's silhouette. Each point's label
gives the reading of the letters' own crops too. The curve the Figure
control's legibility half and the Legible preset are chosen from.

    scripts/clearance_sweep.py --out clearance-sweep            # runs every point, then plots
    scripts/clearance_sweep.py --out clearance-sweep --plot-only

Each point is one `scripts/eval.py` run in `OUT/<name>`; the plot is
`OUT/clearance-tradeoff.png`, the table `OUT/clearance-tradeoff.md`.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sweep import FIGURE_COLUMNS, chart, figure_cells, run_points  # noqa: E402

# (name, series, settings). The Legible series is the preset's Fill and Weight
# with the Figure control on its legibility half: Figure 0.5 is no clearance,
# 0.35 is lambda_clear 0.03, 0 is 0.1 (the preset).
LEGIBLE = ["--control=fill=0", "--control=weight=0.1"]
POINTS = [
    ("clear-0", "defaults", ["stage1.lambda_clear=0"]),
    ("clear-0.003", "defaults", ["stage1.lambda_clear=0.003"]),
    ("clear-0.01", "defaults", ["stage1.lambda_clear=0.01"]),
    ("clear-0.03", "defaults", ["stage1.lambda_clear=0.03"]),
    ("clear-0.1", "defaults", ["stage1.lambda_clear=0.1"]),
    ("legible-clear-0", "Legible", LEGIBLE + ["--control=figure=0.5"]),
    ("legible-clear-0.03", "Legible", LEGIBLE + ["--control=figure=0.35"]),
    ("legible-clear-0.1", "Legible", LEGIBLE + ["--control=figure=0"]),
]

COLOURS = {"defaults": (30, 80, 180), "Legible": (200, 110, 20)}


def plot(rows, out):
    img, d, at = chart(
        (0.3, 0.8),
        (0.1, 0.6),
        (0.55, "final IoU 0.55 (goal)"),
        (0.1, ""),
        "median IoU of the final calligram (seen at 96 px) with the prompt's silhouette",
        "Tesseract, each letter read in place (its box of the calligram)",
        x_ticks=11,
        y_ticks=6,
        size=(860, 560),
    )
    for series, colour in COLOURS.items():
        pts = [r for r in rows if r["series"] == series and r.get("calligram_iou_median") is not None]
        xy = [at(r["calligram_iou_median"], r["tesseract_in_context"]) for r in pts]
        if len(xy) > 1:
            d.line(xy, fill=colour, width=2)
        for r, (px, py) in zip(pts, xy):
            d.ellipse([px - 5, py - 5, px + 5, py + 5], fill=colour)
            lam = r["name"].rsplit("-", 1)[1]
            label = f"{series} {lam}: own {r['tesseract_accuracy'] * 100:.0f} %, top-5 {r['calligram_top5'] * 100:.0f} %"
            d.text((px + 8, py - 6), label, fill=colour)
    img.save(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    rows = run_points([(n, p) for n, _, p in POINTS], args.out, args.seeds, None, args.plot_only)
    series = {n: s for n, s, _ in POINTS}
    for r in rows:
        r["series"] = series[r["name"]]
    lines = [f"| point | settings | {FIGURE_COLUMNS} |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | `{r['settings']}` | {figure_cells(r)} |")
    (args.out / "clearance-tradeoff.md").write_text("\n".join(lines) + "\n")
    plot(rows, args.out / "clearance-tradeoff.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
