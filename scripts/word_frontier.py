#!/usr/bin/python3
"""One word's figure against its letters: the same (text, prompt) run from
the defaults to the figure first, every seed's final calligram side by side,
so the point where the figure appears can be seen next to what the letters
read there.

    scripts/word_frontier.py --out frontier                          # camel / camel, seeds 0 1 2
    scripts/word_frontier.py --out frontier --text fish --prompt fish
    scripts/word_frontier.py --out frontier --plot-only              # re-draws finished points

Each point is one `scripts/eval.py` run on a one-word set in `OUT/<name>`;
the sheet is `OUT/frontier.png` (a column per point, a row per seed, the
point's readings above it), the table `OUT/frontier.md`.
"""

import argparse
import json
from pathlib import Path

from eval import folder_for
from sweep import FIGURE_COLUMNS, figure_cells, run_points

# (name, settings): the defaults, then the Figure control towards 1 with the
# letters filling their regions, and the readability force off with the
# pose limits kept (what the force alone holds back).
POINTS = [
    ("defaults", []),
    ("figure-0.75-fill-1", ["--control=figure=0.75", "--control=fill=1"]),
    ("figure-0.85-fill-1", ["--control=figure=0.85", "--control=fill=1"]),
    ("figure-0.9-fill-1", ["--control=figure=0.9", "--control=fill=1"]),
    ("figure-1-fill-1", ["--control=figure=1", "--control=fill=1"]),
    (
        "no-read-force-fill-1",
        ["stage1.lambda_read=0", "stage1.lambda_inside=0", "stage2.fill=1"],
    ),
]


def sheet(rows, out, text, prompt, seeds, side=260, header=44):
    from PIL import Image, ImageDraw

    img = Image.new("RGB", (side * len(rows), header + side * len(seeds)), "white")
    d = ImageDraw.Draw(img)
    for i, r in enumerate(rows):
        x = i * side
        d.text((x + 6, 4), r["name"], fill="black")
        d.text(
            (x + 6, 17),
            f"own {r['tesseract_accuracy'] * 100:.0f} %  in place {r['tesseract_in_context'] * 100:.0f} %",
            fill="black",
        )
        d.text((x + 6, 30), f"final IoU {r['calligram_iou_median']:.2f}", fill="black")
        for k, seed in enumerate(seeds):
            png = out / r["name"] / folder_for(text, prompt, seed) / "calligram.png"
            if png.exists():
                img.paste(Image.open(png).convert("RGB").resize((side, side)), (x, header + k * side))
        if i:
            d.line([x, 0, x, img.height], fill=(200, 200, 200))
    img.save(out / "frontier.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--text", default="camel")
    ap.add_argument("--prompt", default="camel")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    word_set = args.out / "set.json"
    word_set.write_text(
        json.dumps(
            {
                "about": f"{args.text} / {args.prompt} only (scripts/word_frontier.py)",
                "short": [args.text],
                "entries": [{"text": args.text, "prompt": args.prompt}],
            }
        )
    )
    points = [(name, [f"--set={word_set}", *settings]) for name, settings in POINTS]
    rows = run_points(points, args.out, args.seeds, "defaults", args.plot_only)
    seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    lines = [f"| point | settings | {FIGURE_COLUMNS} |", "|---|---|---|---|---|---|---|---|---|"]
    settings = dict(POINTS)
    for r in rows:
        lines.append(f"| {r['name']} | {' '.join(settings[r['name']]) or 'the defaults'} | {figure_cells(r)} |")
    (args.out / "frontier.md").write_text("\n".join(lines) + "\n")
    sheet(rows, args.out, args.text, args.prompt, seeds)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
