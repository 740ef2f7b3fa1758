#!/usr/bin/python3
"""Quality benchmark: readability and figure of calligrams over a public set.

Runs `telligram batch` on every (word, prompt) of tests/quality/set.json for
each seed, then measures

* per-letter readability by an independent OCR, Tesseract (Debian
  `tesseract-ocr`, `--psm 10` on the single-character crops of
  `letters/NNN_C.png`, each cut to its ink and scaled to 28 px of ink height
  with a 10 px white border, compared case-insensitively),
* the same reading in place (`tesseract_in_context`): each letter's ink box
  (report.json `bbox`) cut from the whole `calligram.png`, its neighbours' ink
  and the white between letters included, as a reader sees the letter,
* per-letter readability by the product's own scorer (report.json),
* the figure of Stage 1: IoU of the occupancy with the prompt's silhouette,
* the figure of the final calligram: its IoU with the prompt's silhouette seen
  at the semantic resolution (report.json `calligram_iou`), its coverage of
  the occupancy (`calligram_coverage`), and — a check nothing in the product
  optimises — the rank of the prompt among every name of the silhouette
  library by shape match (`telligram figure-rank`), for the calligram and for
  the occupancy (top-5 share, median rank),
* the max region ratio and the time per word,

and writes `letters.csv` (one row per letter), `words.csv`, `summary.json`,
`summary.md` and `contact_sheet.png` into the output folder.

Tesseract is only used here, to measure: the product itself never calls it.

    scripts/eval.py --out eval-out                       # the full set, seeds 0 1 2
    scripts/eval.py --out eval-out --short --seeds 0     # the test suite's short version
    scripts/eval.py --out sweep/a --param stage1.lambda_read=2 --param stage1.max_rotation=20
"""

import argparse
import csv
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def parse_value(text):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def params_overlay(pairs):
    """`section.key=value` pairs to a nested dict (values parsed as JSON when they parse)."""
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or "." not in key:
            sys.exit(f"--param wants section.key=value, got {pair!r}")
        section, field = key.split(".", 1)
        out.setdefault(section, {})[field] = parse_value(value)
    return out


def folder_for(text, prompt, seed):
    safe = "".join(c if c.isalnum() else "_" for c in text)
    return f"{safe}-{prompt.replace(' ', '_')}-s{seed}"


def run_batch(binary, jobs, out, workers):
    out.mkdir(parents=True, exist_ok=True)
    jobs_file = out / "jobs.jsonl"
    with jobs_file.open("w") as f:
        for job in jobs:
            f.write(json.dumps(job) + "\n")
    procs = []
    for i in range(workers):
        log = (out / f"batch-{i}.log").open("w")
        procs.append(
            subprocess.Popen(
                [str(binary), "batch", str(jobs_file), "--out-dir", str(out), "--shard", f"{i}/{workers}"],
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        )
    failed = [p for p in procs if p.wait() != 0]
    if failed:
        print(f"warning: {len(failed)} batch shard(s) reported failures; see {out}/batch-*.log", file=sys.stderr)


# Tesseract's recogniser is trained on text lines a few tens of pixels high; on
# a lone glyph hundreds of pixels tall, --psm 10 misses clean letters. Every
# crop is therefore shown to it the same way, as OCR input is normalised: cut to
# its ink, scaled to OCR_HEIGHT pixels of ink height (aspect kept), with a
# white border of OCR_BORDER pixels.
OCR_HEIGHT = 28
OCR_BORDER = 10


def tesseract_one(args):
    src, dst = args
    from PIL import Image, ImageOps

    img = Image.open(src).convert("L")
    box = ImageOps.invert(img).getbbox()
    if box:
        img = img.crop(box)
        width = max(1, round(img.width * OCR_HEIGHT / img.height))
        img = img.resize((width, OCR_HEIGHT), Image.LANCZOS)
    img = ImageOps.expand(img, border=OCR_BORDER, fill=255)
    img.save(dst)
    run = subprocess.run(["tesseract", dst, "stdout", "--psm", "10", "-l", "eng"], capture_output=True, text=True)
    return "".join(run.stdout.split())


def tesseract_read(paths, workdir, workers):
    """Tesseract's single-character reading of each image, one process per image."""
    if not paths:
        return []
    if shutil.which("tesseract") is None:
        sys.exit("tesseract is not installed (Debian: apt-get install tesseract-ocr)")
    from multiprocessing import Pool

    workdir.mkdir(parents=True, exist_ok=True)
    jobs = [(p, str(workdir / f"{i:05d}.png")) for i, p in enumerate(paths)]
    with Pool(max(1, workers)) as pool:
        return pool.map(tesseract_one, jobs)


def context_crop(calligram, bbox, folder, i):
    """The letter's ink box cut from the whole calligram (its neighbours' ink and
    the white between letters included): the letter as a reader sees it in place.
    The path of the crop written, or None without a box."""
    if not bbox or bbox[2] <= bbox[0] or bbox[3] <= bbox[1] or not calligram.exists():
        return None
    from PIL import Image

    img = Image.open(calligram)
    if img.mode in ("RGBA", "LA"):
        white = Image.new("RGBA", img.size, (255, 255, 255, 255))
        img = Image.alpha_composite(white, img.convert("RGBA"))
    img = img.convert("L")
    w, h = img.size
    box = (int(bbox[0] * w), int(bbox[1] * h), max(int(bbox[0] * w) + 1, round(bbox[2] * w)),
           max(int(bbox[1] * h) + 1, round(bbox[3] * h)))
    folder.mkdir(parents=True, exist_ok=True)
    dst = folder / f"{i:05d}.png"
    img.crop(box).point(lambda v: 255 if v >= 128 else 0).save(dst)
    return str(dst)


def letter_ok(want, read):
    """Case-insensitive: the reading is the letter, in one case or both
    (Tesseract answers "Cc" or "xX" for letters whose cases look alike)."""
    return len(read) > 0 and set(read.lower()) == {want.lower()}


def fmt(v):
    return "n/a" if v is None else f"{v:.2f}"


def figure_ranks(binary, dirs):
    """`telligram figure-rank` over the job folders: {dir: its JSON line}."""
    if not dirs:
        return {}
    run = subprocess.run([str(binary), "figure-rank", *dirs], capture_output=True, text=True)
    if run.returncode != 0:
        print(f"warning: figure-rank failed: {run.stderr.strip()}", file=sys.stderr)
        return {}
    return {line["dir"]: line for line in map(json.loads, run.stdout.splitlines()) if line}


def median_of(rows, key):
    vals = [r[key] for r in rows if r.get(key) is not None]
    return statistics.median(vals) if vals else None


def share_of(rows, key, pred):
    vals = [r[key] for r in rows if r.get(key) is not None]
    return sum(1 for v in vals if pred(v)) / len(vals) if vals else None


def figure_summary(word_rows, letter_rows):
    """The per-seed (or whole-set) numbers of both halves of a calligram."""
    n = len(letter_rows)
    return {
        "words": len(word_rows),
        "letters": n,
        "tesseract_accuracy": sum(r["ocr_ok"] for r in letter_rows) / max(n, 1),
        "tesseract_in_context": sum(r.get("context_ok", False) for r in letter_rows) / max(n, 1),
        "scorer_mean": statistics.fmean([r["scorer"] for r in letter_rows]) if n else 0.0,
        "iou_median": median_of(word_rows, "iou"),
        "calligram_iou_median": median_of(word_rows, "calligram_iou"),
        "calligram_coverage_median": median_of(word_rows, "calligram_coverage"),
        "calligram_rank_median": median_of(word_rows, "calligram_rank"),
        "calligram_top5": share_of(word_rows, "calligram_rank", lambda r: r <= 5),
        "occupancy_rank_median": median_of(word_rows, "occupancy_rank"),
        "occupancy_top5": share_of(word_rows, "occupancy_rank", lambda r: r <= 5),
    }


def contact_sheet(rows, out, cell=220):
    try:
        from PIL import Image, ImageDraw
    except ImportError:
        print("warning: no Pillow (Debian python3-pil); contact sheet skipped", file=sys.stderr)
        return
    cols = 8
    n = len(rows)
    sheet = Image.new("RGB", (cols * cell, ((n + cols - 1) // cols) * (cell + 30)), "white")
    draw = ImageDraw.Draw(sheet)
    for i, r in enumerate(rows):
        x, y = (i % cols) * cell, (i // cols) * (cell + 30)
        png = Path(r["dir"]) / "calligram.png"
        if png.exists():
            img = Image.open(png).convert("RGB")
            img.thumbnail((cell - 8, cell - 8))
            sheet.paste(img, (x + 4, y + 4))
        label = f"{r['text'].replace(chr(10), '/')} s{r['seed']}  ocr {r['ocr_read']}/{r['letters']}"
        figure = f"iou {fmt(r['iou'])} / final {fmt(r['calligram_iou'])}  rank {r.get('calligram_rank') or '-'}"
        draw.text((x + 4, y + cell), label, fill="black")
        draw.text((x + 4, y + cell + 12), figure, fill="black")
    sheet.save(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--set", default=ROOT / "tests/quality/set.json", type=Path)
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--short", action="store_true", help="only the set's short list")
    ap.add_argument("--param", action="append", default=[], help="section.key=value, repeatable")
    ap.add_argument("--preset", help="a shipped preset (Legible, Balanced, Figure first), applied over --param")
    ap.add_argument("--control", action="append", default=[], help="figure|fill|weight=V, applied last, repeatable")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--binary", default=ROOT / "target/release/telligram", type=Path)
    ap.add_argument("--measure-only", action="store_true", help="reuse finished runs in --out")
    args = ap.parse_args()

    spec = json.loads(args.set.read_text())
    entries = spec["entries"]
    if args.short:
        keep = set(spec["short"])
        entries = [e for e in entries if e["text"] in keep]
    seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    overlay = params_overlay(args.param)
    jobs = []
    for e in entries:
        for s in seeds:
            job = {"text": e["text"], "prompt": e["prompt"], "seed": s, "name": folder_for(e["text"], e["prompt"], s)}
            if overlay:
                job["params"] = overlay
            if args.preset:
                job["preset"] = args.preset
            if args.control:
                job["controls"] = {k: float(v) for k, _, v in (c.partition("=") for c in args.control)}
            jobs.append(job)

    start = time.time()
    if not args.measure_only:
        if not args.binary.exists():
            sys.exit(f"{args.binary} does not exist: build first (scripts/setup.sh)")
        run_batch(args.binary, jobs, args.out, args.workers)
    wall = time.time() - start

    letter_rows, word_rows, crops, context = [], [], [], []
    for job in jobs:
        d = args.out / job["name"]
        rep_path = d / "report.json"
        if not rep_path.exists():
            print(f"warning: {d} has no report.json (the job failed)", file=sys.stderr)
            continue
        rep = json.loads(rep_path.read_text())
        files = sorted((d / "letters").glob("*.png"))
        for f, letter in zip(files, rep["letters"]):
            crops.append(str(f))
            context.append(context_crop(d / "calligram.png", letter.get("bbox"), args.out / "context-crops", len(context)))
            letter_rows.append(
                {
                    "dir": str(d),
                    "text": job["text"],
                    "seed": job["seed"],
                    "index": letter["index"],
                    "ch": letter["ch"],
                    "scorer": letter["readability"],
                    "file": str(f),
                }
            )
        word_rows.append(
            {
                "dir": str(d),
                "text": job["text"],
                "prompt": job["prompt"],
                "seed": job["seed"],
                "iou": rep["iou_final"],
                "iou_initial": rep["iou_initial"],
                "calligram_iou": rep.get("calligram_iou"),
                "calligram_coverage": rep.get("calligram_coverage"),
                "max_region_ratio": rep["max_region_ratio"],
                "seconds": (rep["timings"]["stage1_ms"] + rep["timings"]["stage2_ms"]) / 1e3,
                "ms_per_iteration": rep["timings"]["ms_per_iteration"],
            }
        )
    ranks = figure_ranks(args.binary, [w["dir"] for w in word_rows])
    for w in word_rows:
        line = ranks.get(w["dir"], {})
        for what in ("calligram", "occupancy"):
            r = line.get(what) or {}
            w[f"{what}_rank"] = r.get("rank")
            w[f"{what}_best_name"] = r.get("best_name")
    reads = tesseract_read(crops, args.out / "ocr-input", args.workers)
    for row, read in zip(letter_rows, reads):
        row["tesseract"] = read
        row["ocr_ok"] = letter_ok(row["ch"], read)
        row["scorer_ok"] = row["scorer"] >= 0.5
    present = [i for i, c in enumerate(context) if c]
    context_reads = tesseract_read([context[i] for i in present], args.out / "ocr-context", args.workers)
    for row in letter_rows:
        row["tesseract_context"] = ""
        row["context_ok"] = False
    for i, read in zip(present, context_reads):
        letter_rows[i]["tesseract_context"] = read
        letter_rows[i]["context_ok"] = letter_ok(letter_rows[i]["ch"], read)
    for w in word_rows:
        mine = [r for r in letter_rows if r["dir"] == w["dir"]]
        w["letters"] = len(mine)
        w["ocr_read"] = sum(r["ocr_ok"] for r in mine)
        w["scorer_mean"] = statistics.fmean([r["scorer"] for r in mine]) if mine else 0.0

    n = len(letter_rows)
    agree = sum(r["ocr_ok"] == r["scorer_ok"] for r in letter_rows)
    says = [r for r in letter_rows if r["scorer_ok"]]
    summary = {
        "words": len(word_rows),
        "runs_failed": len(jobs) - len(word_rows),
        "letters": n,
        "tesseract_accuracy": sum(r["ocr_ok"] for r in letter_rows) / max(n, 1),
        "scorer_mean": statistics.fmean([r["scorer"] for r in letter_rows]) if n else 0.0,
        "scorer_readable_fraction": len(says) / max(n, 1),
        "scorer_tesseract_agreement": agree / max(n, 1),
        "precision_scorer_readable": sum(r["ocr_ok"] for r in says) / max(len(says), 1),
        "iou_median": statistics.median([w["iou"] for w in word_rows]) if word_rows else 0.0,
        "iou_mean": statistics.fmean([w["iou"] for w in word_rows]) if word_rows else 0.0,
        "max_region_ratio_mean": statistics.fmean([w["max_region_ratio"] for w in word_rows]) if word_rows else 0.0,
        "seconds_per_word_mean": statistics.fmean([w["seconds"] for w in word_rows]) if word_rows else 0.0,
        "ms_per_iteration_mean": statistics.fmean([w["ms_per_iteration"] for w in word_rows]) if word_rows else 0.0,
        "wall_seconds": wall,
        **{k: v for k, v in figure_summary(word_rows, letter_rows).items() if k not in ("words", "letters")},
        "per_seed": {
            str(s): figure_summary(
                [w for w in word_rows if w["seed"] == s], [r for r in letter_rows if r["seed"] == s]
            )
            for s in seeds
        },
        "params": overlay,
        "preset": args.preset,
        "controls": args.control,
        "seeds": seeds,
    }
    with (args.out / "letters.csv").open("w", newline="") as f:
        cols = ["text", "seed", "index", "ch", "tesseract", "ocr_ok", "tesseract_context", "context_ok", "scorer",
                "scorer_ok", "file"]
        wr = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        wr.writeheader()
        wr.writerows(letter_rows)
    with (args.out / "words.csv").open("w", newline="") as f:
        cols = ["text", "prompt", "seed", "letters", "ocr_read", "scorer_mean", "iou_initial", "iou", "calligram_iou",
                "calligram_coverage", "calligram_rank", "calligram_best_name", "occupancy_rank", "max_region_ratio", "seconds"]
        wr = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        wr.writeheader()
        wr.writerows(word_rows)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    lines = [
        "| word | prompt | seed | Tesseract | scorer (mean) | Stage 1 IoU | final IoU | final coverage "
        "| final rank (best match) | occupancy rank | max region | s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for w in word_rows:
        lines.append(
            f"| {w['text'].replace(chr(10), '/')} | {w['prompt']} | {w['seed']} | {w['ocr_read']}/{w['letters']} "
            f"| {w['scorer_mean']:.2f} | {fmt(w['iou'])} | {fmt(w['calligram_iou'])} | {fmt(w['calligram_coverage'])} "
            f"| {w['calligram_rank'] or '-'} ({w['calligram_best_name'] or '-'}) | {w['occupancy_rank'] or '-'} "
            f"| {w['max_region_ratio']:.2f} | {w['seconds']:.1f} |"
        )
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    contact_sheet(word_rows, args.out / "contact_sheet.png")
    print(json.dumps({k: v for k, v in summary.items() if k not in ("params", "per_seed")}, indent=2))
    for seed, per in summary["per_seed"].items():
        print(f"seed {seed}: " + ", ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in per.items()))


if __name__ == "__main__":
    main()
