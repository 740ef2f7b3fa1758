#!/usr/bin/python3
"""Readability against figure: sweep Stage 1 settings over the quality set and
plot Tesseract accuracy against the median Stage 1 IoU with the prompt's
silhouette (the trade-off the defaults are chosen from).

    scripts/sweep.py --out sweep                      # runs every point, then plots
    scripts/sweep.py --out sweep --plot-only          # re-plots finished points

Each point is one `scripts/eval.py` run (full set, seeds from --seeds) in
`OUT/<name>`; the plot is `OUT/tradeoff.png`, the table `OUT/tradeoff.md`.
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# (name, params): the readability weight from off to dominant, and the pose
# limits alone; the defaults are one of these points.
POINTS = [
    ("no-read-no-limits", ["stage1.lambda_read=0", "stage1.limit_stiffness=0"]),
    ("limits-only", ["stage1.lambda_read=0"]),
    ("read-2", ["stage1.lambda_read=2"]),
    ("read-5", ["stage1.lambda_read=5"]),
    ("read-20", ["stage1.lambda_read=20"]),
]


def chart(x_range, y_range, x_goal, y_goal, x_label, y_label, x_ticks=7, y_ticks=9, size=(760, 520)):
    """A blank chart with ticks, axis labels and the two goal lines; returns
    (image, draw, at) where at(x, y) gives the pixel of a data point."""
    from PIL import Image, ImageDraw

    (w, h), m = size, 70
    img = Image.new("RGB", (w, h), "white")
    d = ImageDraw.Draw(img)
    (x0, x1), (y0, y1) = x_range, y_range

    def at(x, y):
        return (m + (x - x0) / (x1 - x0) * (w - 2 * m), h - m - (y - y0) / (y1 - y0) * (h - 2 * m))

    d.rectangle([m, m, w - m, h - m], outline="black")
    for k in range(x_ticks):
        v = x0 + k * (x1 - x0) / (x_ticks - 1)
        px, _ = at(v, y0)
        d.line([px, h - m, px, h - m + 5], fill="black")
        d.text((px - 12, h - m + 8), f"{v:.2f}", fill="black")
    for k in range(y_ticks):
        v = y0 + k * (y1 - y0) / (y_ticks - 1)
        _, py = at(x0, v)
        d.line([m - 5, py, m, py], fill="black")
        d.text((m - 40, py - 6), f"{v * 100:.0f}%", fill="black")
    gx, _ = at(x_goal[0], y0)
    _, gy = at(x0, y_goal[0])
    d.line([gx, m, gx, h - m], fill=(200, 200, 200))
    d.line([m, gy, w - m, gy], fill=(200, 200, 200))
    d.text((gx + 4, m + 4), x_goal[1], fill=(120, 120, 120))
    d.text((w - m - 90, gy - 14), y_goal[1], fill=(120, 120, 120))
    d.text((w / 2 - 3.5 * len(x_label), h - 30), x_label, fill="black")
    d.text((8, 20), y_label, fill="black")
    return img, d, at


def dot(d, at, x, y, label, default, dy=0):
    """A point with its label beside it (`dy` px lower, to step clear of another label)."""
    colour = (200, 40, 40) if default else (30, 80, 180)
    px, py = at(x, y)
    d.ellipse([px - 5, py - 5, px + 5, py + 5], fill=colour)
    d.text((px + 8, py - 6 + dy), label + (" (default)" if default else ""), fill=colour)


def free_y(taken, x0, x1, y, step=13):
    """The first height at or below `y` where a label spanning x0..x1 px
    clears every box in `taken` ((x0, x1, y): labels and dots); the label's
    box is added to `taken`."""
    while any(a < x1 and x0 < b and abs(y - ty) < step for a, b, ty in taken):
        y += step
    taken.append((x0, x1, y))
    return y


def dot_boxes(xy):
    """The boxes of the dots at pixels `xy`, for [`free_y`]."""
    return [(px - 6, px + 6, py - 6) for px, py in xy]


def label_width(label):
    """About how wide the default font draws `label`, px."""
    return 6 * len(label)


# The readability and figure columns every sweep's table shares.
FIGURE_COLUMNS = (
    "Tesseract (own crops) | in place | Stage 1 IoU | final IoU | final coverage "
    "| final top-5 (median rank) | occupancy top-5"
)


def figure_cells(r):
    """A point's summary as the cells of [`FIGURE_COLUMNS`] (n/a where a
    measure is missing)."""

    def pct(k, f=".1f"):
        return "n/a" if r.get(k) is None else f"{r[k] * 100:{f}} %"

    def num(k, f=".3f"):
        return "n/a" if r.get(k) is None else format(r[k], f)

    rank = r.get("calligram_rank_median")
    top5 = pct("calligram_top5", ".0f") + ("" if rank is None else f" ({rank})")
    return " | ".join(
        [
            pct("tesseract_accuracy"),
            pct("tesseract_in_context"),
            num("iou_median"),
            num("calligram_iou_median"),
            num("calligram_coverage_median", ".2f"),
            top5,
            pct("occupancy_top5", ".0f"),
        ]
    )


def run_points(points, out, seeds, default, plot_only):
    """Runs `scripts/eval.py` for every (name, params) point not finished in
    `out/<name>` (unless plot_only) and returns the finished summaries."""
    rows = []
    for name, params in points:
        d = out / name
        if not plot_only and not (d / "summary.json").exists():
            cmd = [sys.executable, str(ROOT / "scripts/eval.py"), "--out", str(d), "--seeds", seeds]
            for p in params:
                # "section.key=value", or an eval.py option as one word ("--control=fill=0").
                cmd += [p] if p.startswith("--") else ["--param", p]
            print("running", name, file=sys.stderr)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        if (d / "summary.json").exists():
            s = json.loads((d / "summary.json").read_text())
            s["name"], s["settings"] = name, " ".join(params)
            s["default"] = name == default
            rows.append(s)
    return rows


def plot(rows, out):
    img, d, at = chart(
        (0.3, 0.9),
        (0.0, 0.8),
        (0.60, "IoU 0.60"),
        (0.55, "55 % goal"),
        "median Stage 1 IoU with the prompt's silhouette",
        "per-letter Tesseract accuracy (case-insensitive)",
    )
    for r in rows:
        dot(d, at, r["iou_median"], r["tesseract_accuracy"], r["name"], r.get("default"))
    img.save(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--default", default="read-20", help="the point the defaults sit on")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    rows = run_points(POINTS, args.out, args.seeds, args.default, args.plot_only)
    lines = ["| point | settings | Tesseract | scorer (mean) | median IoU | max region |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['name']} | {r['settings']} | {r['tesseract_accuracy'] * 100:.1f} % | {r['scorer_mean']:.2f} "
            f"| {r['iou_median']:.3f} | {r['max_region_ratio_mean']:.2f} |"
        )
    (args.out / "tradeoff.md").write_text("\n".join(lines) + "\n")
    plot(rows, args.out / "tradeoff.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
