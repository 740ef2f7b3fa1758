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


def plot(rows, out):
    from PIL import Image, ImageDraw

    w, h, m = 760, 520, 70
    img = Image.new("RGB", (w, h), "white")
    d = ImageDraw.Draw(img)
    x0, x1, y0, y1 = 0.3, 0.9, 0.0, 0.8

    def at(iou, acc):
        return (m + (iou - x0) / (x1 - x0) * (w - 2 * m), h - m - (acc - y0) / (y1 - y0) * (h - 2 * m))

    d.rectangle([m, m, w - m, h - m], outline="black")
    for k in range(7):
        v = x0 + k * (x1 - x0) / 6
        px, _ = at(v, y0)
        d.line([px, h - m, px, h - m + 5], fill="black")
        d.text((px - 12, h - m + 8), f"{v:.2f}", fill="black")
    for k in range(9):
        v = y0 + k * (y1 - y0) / 8
        _, py = at(x0, v)
        d.line([m - 5, py, m, py], fill="black")
        d.text((m - 40, py - 6), f"{v * 100:.0f}%", fill="black")
    # The goals: accuracy >= 55 %, median IoU >= 0.60.
    gx, _ = at(0.60, 0)
    _, gy = at(0, 0.55)
    d.line([gx, m, gx, h - m], fill=(200, 200, 200))
    d.line([m, gy, w - m, gy], fill=(200, 200, 200))
    d.text((gx + 4, m + 4), "IoU 0.60", fill=(120, 120, 120))
    d.text((w - m - 90, gy - 14), "55 % goal", fill=(120, 120, 120))
    for r in rows:
        px, py = at(r["iou_median"], r["tesseract_accuracy"])
        colour = (200, 40, 40) if r.get("default") else (30, 80, 180)
        d.ellipse([px - 5, py - 5, px + 5, py + 5], fill=colour)
        d.text((px + 8, py - 6), r["name"] + (" (default)" if r.get("default") else ""), fill=colour)
    d.text((w / 2 - 150, h - 30), "median Stage 1 IoU with the prompt's silhouette", fill="black")
    d.text((8, 20), "per-letter Tesseract accuracy (case-insensitive)", fill="black")
    img.save(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--default", default="read-20", help="the point the defaults sit on")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    rows = []
    for name, params in POINTS:
        d = args.out / name
        if not args.plot_only and not (d / "summary.json").exists():
            cmd = [sys.executable, str(ROOT / "scripts/eval.py"), "--out", str(d), "--seeds", args.seeds]
            for p in params:
                cmd += ["--param", p]
            print("running", name, file=sys.stderr)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        if (d / "summary.json").exists():
            s = json.loads((d / "summary.json").read_text())
            s["name"] = name
            s["default"] = name == args.default
            rows.append(s)
    lines = ["| point | settings | Tesseract | scorer (mean) | median IoU | max region |", "|---|---|---|---|---|---|"]
    for (name, params), r in zip([p for p in POINTS if any(r["name"] == p[0] for r in rows)], rows):
        lines.append(
            f"| {name} | {' '.join(params)} | {r['tesseract_accuracy'] * 100:.1f} % | {r['scorer_mean']:.2f} "
            f"| {r['iou_median']:.3f} | {r['max_region_ratio_mean']:.2f} |"
        )
    (args.out / "tradeoff.md").write_text("\n".join(lines) + "\n")
    plot(rows, args.out / "tradeoff.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
