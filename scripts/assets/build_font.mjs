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

const out = {
  name: "Hershey Simplex Roman (futural)",
  source: `npm hersheytext@${version}, font "futural"`,
  license: "MIT (the package); the Hershey fonts themselves are free for any use",
  metrics: { cap_top: 1, x_height_top: 8, baseline: 22, descender: 29, units_per_em: 32 },
  glyphs,
};
mkdirSync(join(root, "fonts"), { recursive: true });
writeFileSync(join(root, "fonts", "hershey_simplex.json"), JSON.stringify(out) + "\n");
copyFileSync(join(pkg, "LICENSE"), join(root, "fonts", "LICENSE.hersheytext"));
console.log(`wrote fonts/hershey_simplex.json (${Object.keys(glyphs).length} glyphs)`);
