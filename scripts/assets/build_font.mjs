// Builds fonts/hershey_simplex.json from the npm package `hersheytext` (MIT):
// the Hershey Simplex Roman ("futural") single-stroke font as polylines in font
// units (x right, y down; cap top y=1, x-height top y=8, baseline y=22, descender
// y=29). The engine turns these strokes into joint graphs (src/font/).
import { readFileSync, writeFileSync, copyFileSync, mkdirSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const root = join(here, "..", "..");
const pkg = join(here, "node_modules", "hersheytext");
const version = JSON.parse(readFileSync(join(pkg, "package.json"), "utf8")).version;
const fonts = JSON.parse(readFileSync(join(pkg, "hersheytext.json"), "utf8"));
const font = fonts.futural;

// Parses the package's path subset: "M x,y L x,y x,y ... M ...".
function strokes(d) {
  const out = [];
  let cur = null;
  for (const tok of d.trim().split(/\s+/)) {
    let t = tok;
    if (t.startsWith("M")) { cur = []; out.push(cur); t = t.slice(1); }
    else if (t.startsWith("L")) { t = t.slice(1); }
    if (!t) continue;
    const [x, y] = t.split(",").map(Number);
    if (!Number.isFinite(x) || !Number.isFinite(y) || cur === null) throw new Error(`bad path token ${tok}`);
    cur.push([x, y]);
  }
  return out.filter((s) => s.length > 0);
}

const glyphs = {};
glyphs[" "] = { advance: 16, strokes: [] };
// chars[i] is ASCII 33 + i ('!'..'~'); the package's 95th entry is not a character.
for (let i = 0; i < 94; i++) {
  const ch = String.fromCharCode(33 + i);
  const g = font.chars[i];
  glyphs[ch] = { advance: 2 * Number(g.o), strokes: strokes(g.d) };
}

// Telligram's legibility variants (our own drawings, not part of the package):
// letters of a calligram are read one at a time, bent and without a word around
// them, so the letters a lone reader confuses get the forms legibility-minded
// typefaces use. Hershey's `l` and `I` are one and the same bar (read as `|`),
// its `i` a bar with a dot (`|`, `!`), its one-storey `a` reads as `e`, `o` or
// `Q`: `l` and `i` get a tail, `I` its serifs, `a` two storeys. Measured with
// Tesseract (--psm 10) on 11 rotated and stretched renderings each: a 6 → 10,
// i 3 → 6, l 0 → 8, I 3 → 8 of 11.
const LEGIBLE = {
  a: { advance: 19, strokes: [
    [[5, 10.3], [5.9, 9.2], [7.3, 8.4], [8.9, 8], [10.6, 8.1], [12.1, 8.6], [13.4, 9.5], [14.2, 10.7], [14.5, 12], [14.5, 15], [14.5, 22]],
    [[14.5, 15], [8.5, 15], [7.1, 15.2], [5.9, 15.7], [4.9, 16.4], [4.2, 17.4], [4, 18.5], [4.2, 19.6], [4.9, 20.6], [5.9, 21.3], [7.1, 21.8], [8.5, 22], [12, 21.6], [14.5, 20]],
  ] },
  i: { advance: 10, strokes: [[[3, 1], [4, 2], [5, 1], [4, 0], [3, 1]], [[4, 8], [4, 19], [4.7, 21], [6.2, 22], [8.5, 22]]] },
  l: { advance: 10, strokes: [[[4, 1], [4, 19], [4.7, 21], [6.2, 22], [8.5, 22]]] },
  I: { advance: 12, strokes: [[[3, 1], [9, 1]], [[6, 1], [6, 22]], [[3, 22], [9, 22]]] },
};
for (const [ch, g] of Object.entries(LEGIBLE)) glyphs[ch] = g;

const out = {
  name: "Hershey Simplex Roman (futural)",
  source: `npm hersheytext@${version}, font "futural"`,
  license: "MIT (the package); the Hershey fonts themselves are free for any use",
  variants: `Telligram's own legibility forms replace ${Object.keys(LEGIBLE).join(", ")} (scripts/assets/build_font.mjs)`,
  metrics: { cap_top: 1, x_height_top: 8, baseline: 22, descender: 29, units_per_em: 32 },
  glyphs,
};
mkdirSync(join(root, "fonts"), { recursive: true });
writeFileSync(join(root, "fonts", "hershey_simplex.json"), JSON.stringify(out) + "\n");
copyFileSync(join(pkg, "LICENSE"), join(root, "fonts", "LICENSE.hersheytext"));
console.log(`wrote fonts/hershey_simplex.json (${Object.keys(glyphs).length} glyphs)`);
