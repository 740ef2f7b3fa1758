#!/usr/bin/python3
"""Readability against the final calligram's figure: sweep Stage 2's fill
over the quality set and plot Tesseract
accuracy against the final calligram's median IoU with the prompt's
silhouette, with its coverage of the occupancy and top-5 rank beside each
point (the curve `stage2.fill`'s default is chosen from).

    scripts/fill_sweep.py --out fill-sweep             # runs every point, then plots
    scripts/fill_sweep.py --out fill-sweep --plot-only

Each point is one `scripts/eval.py` run in `OUT/<name>`; the plot is
`OUT/fill-tradeoff.png`, the table `OUT/fill-tradeoff.md`.
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

POINTS = [
    ("fill-0", ["stage2.fill=0"]),
    ("fill-0.5", ["stage2.fill=0.5"]),
    ("fill-0.75", ["stage2.fill=0.75"]),
    ("fill-1", ["stage2.fill=1"]),
]


def plot(rows, out):
    from PIL import Image, ImageDraw

    w, h, m = 820, 540, 70
    img = Image.new("RGB", (w, h), "white")
    d = ImageDraw.Draw(img)
    x0, x1, y0, y1 = 0.0, 0.9, 0.3, 0.8

    def at(iou, acc):
        return (m + (iou - x0) / (x1 - x0) * (w - 2 * m), h - m - (acc - y0) / (y1 - y0) * (h - 2 * m))

    d.rectangle([m, m, w - m, h - m], outline="black")
    for k in range(10):
        v = x0 + k * (x1 - x0) / 9
        px, _ = at(v, y0)
        d.line([px, h - m, px, h - m + 5], fill="black")
        d.text((px - 12, h - m + 8), f"{v:.2f}", fill="black")
    for k in range(6):
        v = y0 + k * (y1 - y0) / 5
        _, py = at(x0, v)
        d.line([m - 5, py, m, py], fill="black")
        d.text((m - 40, py - 6), f"{v * 100:.0f}%", fill="black")
    gx, _ = at(0.55, y0)
    _, gy = at(x0, 0.55)
    d.line([gx, m, gx, h - m], fill=(200, 200, 200))
    d.line([m, gy, w - m, gy], fill=(200, 200, 200))
    d.text((gx + 4, m + 4), "final IoU 0.55", fill=(120, 120, 120))
    d.text((w - m - 90, gy - 14), "55 % goal", fill=(120, 120, 120))
    for r in rows:
        if r.get("calligram_iou_median") is None:
            continue
        px, py = at(r["calligram_iou_median"], r["tesseract_accuracy"])
        colour = (200, 40, 40) if r.get("default") else (30, 80, 180)
        d.ellipse([px - 5, py - 5, px + 5, py + 5], fill=colour)
        label = f"{r['name']}{' (default)' if r.get('default') else ''}  cov {r['calligram_coverage_median']:.2f}"
        d.text((px + 8, py - 6), label, fill=colour)
    d.text((w / 2 - 210, h - 30), "median IoU of the final calligram (seen at 96 px) with the prompt's silhouette", fill="black")
    d.text((8, 20), "per-letter Tesseract accuracy (case-insensitive)", fill="black")
    img.save(out)


def pct(v):
    return "n/a" if v is None else f"{v * 100:.0f} %"


def num(v, f=".3f"):
    return "n/a" if v is None else format(v, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--default", default="fill-0.5", help="the point the defaults sit on")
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
            s["name"], s["settings"] = name, " ".join(params)
            s["default"] = name == args.default
            rows.append(s)
    lines = [
        "| point | settings | Tesseract | Stage 1 IoU | final IoU | final coverage | final top-5 | occupancy top-5 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['name']} | {r['settings']} | {r['tesseract_accuracy'] * 100:.1f} % | {num(r['iou_median'])} "
            f"| {num(r['calligram_iou_median'])} | {num(r['calligram_coverage_median'], '.2f')} "
            f"| {pct(r['calligram_top5'])} | {pct(r['occupancy_top5'])} |"
        )
    (args.out / "fill-tradeoff.md").write_text("\n".join(lines) + "\n")
    plot(rows, args.out / "fill-tradeoff.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
