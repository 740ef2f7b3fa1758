// Builds assets/silhouettes.json.gz, the closed-form prior's silhouette library,
// from five open icon sets and emoji keywords:
//   @iconify-json/game-icons                 (CC BY 3.0, game-icons.net authors)
//   @iconify-json/fluent-emoji-high-contrast (MIT, Microsoft)
//   @iconify-json/twemoji                    (CC BY 4.0, Twitter and contributors)
//   @iconify-json/noto                       (Apache 2.0, Google)
//   @iconify-json/fluent-emoji-flat          (MIT, Microsoft)
//   emojilib                                 (MIT) keywords for the emoji icons
// Each record: { name, set, keywords, width, height, body } where body is SVG
// inner markup. The engine rasterises them (src/library/).
//
// The first two sets keep their icons' SVG bodies unchanged. The three colour
// sets contribute their *alpha silhouettes*: each icon is rendered (resvg), its
// coverage thresholded at one half, holes filled, and the outline traced and
// simplified into one black path on a 256-unit grid — colour is ignored, and a
// silhouette costs a few hundred bytes instead of kilobytes of shading. Only
// icons that read as their concept are kept (no faces, flags, keycaps, people,
// hands, symbols, nor emoji Unicode calls a face; see `keepColourIcon`).
import { readFileSync, writeFileSync, copyFileSync, mkdirSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { gzipSync } from "node:zlib";
import { Resvg } from "@resvg/resvg-js";

const here = dirname(fileURLToPath(import.meta.url));
const root = join(here, "..", "..");
const nm = join(here, "node_modules");
const readJson = (...p) => JSON.parse(readFileSync(join(nm, ...p), "utf8"));

const emojilib = readJson("emojilib", "dist", "emoji-en-US.json");
const words = (name) => name.toLowerCase().split(/[-_\s]+/).filter(Boolean);

// Sets whose SVG bodies are kept as they are, and sets traced to alpha silhouettes.
const BODY_SETS = [["game-icons", "@iconify-json/game-icons"], ["fluent-emoji-high-contrast", "@iconify-json/fluent-emoji-high-contrast"]];
const ALPHA_SETS = [["twemoji", "@iconify-json/twemoji"], ["noto", "@iconify-json/noto"], ["fluent-emoji-flat", "@iconify-json/fluent-emoji-flat"]];

// Emoji categories whose icons are whole animals, plants, food, objects, vehicles, places.
const KEEP_CATEGORIES = new Set(["Animals & Nature", "Food & Drink", "Objects", "Travel & Places", "Activities"]);
// Name words that mark a picture that does not read as the concept's silhouette:
// face emoji (`dog-face` for "dog"), clock faces, hands, flags, keycaps, buttons.
const DROP_WORDS = new Set(["face", "oclock", "o-clock", "thirty", "hand", "hands", "flag", "keycap", "button", "sign", "symbol", "skin", "tone"]);

// Emoji that Unicode names a face although the icon name does not say so
// (FOX FACE is `fox`, LION FACE `lion`): emojilib gives them the keyword "face".
// These few carry it without being an animal's head.
const FACE_KEYWORD_OK = new Set(["hedgehog", "spouting-whale", "rainbow", "moai"]);

function keepColourIcon(name, category, keywords) {
  if (!KEEP_CATEGORIES.has(category)) return false;
  const w = words(name);
  if (w.some((x) => DROP_WORDS.has(x))) return false;
  if (/o-?clock|-thirty$/.test(name)) return false;
  if (keywords.includes("face") && !FACE_KEYWORD_OK.has(name)) return false;
  return true;
}

// Keywords of an icon: its name and its words, its aliases, and emojilib's keywords.
function keywordsOf(name, aliases, emoji) {
  const kw = new Set([name.toLowerCase(), ...words(name)]);
  for (const a of aliases || []) { kw.add(a.toLowerCase()); words(a).forEach((w) => kw.add(w)); }
  if (emoji && emojilib[emoji]) for (const k of emojilib[emoji]) { kw.add(k.toLowerCase().replace(/_/g, "-")); words(k).forEach((w) => kw.add(w)); }
  return [...kw].sort();
}

function loadSet(pkgName) {
  const icons = readJson(pkgName, "icons.json");
  // chars.json maps a code point (hex, '-' joined) to an icon name.
  let chars = {};
  try { chars = readJson(pkgName, "chars.json"); } catch { chars = {}; }
  const emojiOf = {};
  for (const [hex, name] of Object.entries(chars)) {
    emojiOf[name] = String.fromCodePoint(...hex.split("-").map((h) => parseInt(h, 16)));
  }
  const aliasesOf = {};
  for (const [alias, a] of Object.entries(icons.aliases || {})) {
    // Aliases with a transform are a different picture; flips are augmentations anyway.
    (aliasesOf[a.parent] ||= []).push(alias);
  }
  return { icons, emojiOf, aliasesOf, version: readJson(pkgName, "package.json").version };
}

// ---- alpha silhouettes -------------------------------------------------------

const RASTER = 128; // px on the icon's longer side
const GRID = 2; // path units per pixel: the traced outline lies on half pixels
const TOLERANCE = 0.6; // px, Douglas–Peucker

/// The icon's coverage at RASTER px: a binary mask, width, height. Drawn on a
/// canvas three times the icon's box and cropped back to it: resvg-js panics on a
/// translucent group that lies wholly outside its canvas (noto's `package` keeps
/// such leftovers beside its box), and what lies outside the box is no part of it.
function coverage(body, w, h) {
  // Colour is ignored: paint servers become plain black.
  const ink = body.replaceAll("currentColor", "#000").replace(/(fill|stroke)="url\(#[^)]*\)"/g, '$1="#000"');
  const svg = `<svg xmlns="http://www.w3.org/2000/svg" viewBox="${-w} ${-h} ${3 * w} ${3 * h}" width="${3 * w}" height="${3 * h}">${ink}</svg>`;
  const fit = w >= h ? { mode: "width", value: 3 * RASTER } : { mode: "height", value: 3 * RASTER };
  const img = new Resvg(svg, { fitTo: fit, background: "rgba(0,0,0,0)" }).render();
  const width = Math.round(img.width / 3), height = Math.round(img.height / 3);
  const px = img.pixels; // a getter that copies: read it once
  const m = new Uint8Array(width * height);
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      m[y * width + x] = px[4 * ((y + height) * img.width + x + width) + 3] >= 128 ? 1 : 0;
    }
  }
  return { m, width, height };
}

/// Fills every background region the border cannot reach (4-connected), as the engine does.
function fillHoles({ m, width, height }) {
  const reached = new Uint8Array(m.length);
  const stack = [];
  const push = (i) => { if (!m[i] && !reached[i]) { reached[i] = 1; stack.push(i); } };
  for (let x = 0; x < width; x++) { push(x); push((height - 1) * width + x); }
  for (let y = 0; y < height; y++) { push(y * width); push(y * width + width - 1); }
  while (stack.length) {
    const i = stack.pop();
    const x = i % width, y = (i - x) / width;
    if (x > 0) push(i - 1);
    if (x + 1 < width) push(i + 1);
    if (y > 0) push(i - width);
    if (y + 1 < height) push(i + width);
  }
  for (let i = 0; i < m.length; i++) if (!m[i] && !reached[i]) m[i] = 1;
}

/// The boundary loops of a hole-free mask as polygons through the midpoints of
/// its pixel edges (corners cut, as marching squares does), in pixel units.
function traceLoops({ m, width, height }) {
  const at = (x, y) => (x >= 0 && y >= 0 && x < width && y < height ? m[y * width + x] : 0);
  // Directed boundary edges with ink on the left, keyed by their start vertex.
  const next = new Map();
  const key = (x, y) => y * (width + 1) + x;
  const add = (x0, y0, x1, y1) => {
    const k = key(x0, y0);
    if (!next.has(k)) next.set(k, []);
    next.get(k).push([x1, y1]);
  };
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      if (!at(x, y)) continue;
      if (!at(x, y - 1)) add(x + 1, y, x, y); // top edge, leftwards
      if (!at(x - 1, y)) add(x, y, x, y + 1); // left edge, downwards
      if (!at(x, y + 1)) add(x, y + 1, x + 1, y + 1); // bottom edge, rightwards
      if (!at(x + 1, y)) add(x + 1, y + 1, x + 1, y); // right edge, upwards
    }
  }
  const loops = [];
  for (const [k0, outs] of next) {
    while (outs.length) {
      let [x, y] = [k0 % (width + 1), Math.floor(k0 / (width + 1))];
      const loop = [];
      let guard = 0;
      let cur = outs.pop();
      while (cur && guard++ < 4 * m.length) {
        loop.push([(x + cur[0]) / 2, (y + cur[1]) / 2]);
        [x, y] = cur;
        const o = next.get(key(x, y));
        cur = o && o.length ? o.pop() : null;
        if (key(x, y) === k0 && !cur) break;
      }
      if (loop.length >= 3) loops.push(loop);
    }
  }
  return loops;
}

/// Douglas–Peucker on a closed polygon.
function simplify(loop, tol) {
  const n = loop.length;
  if (n <= 4) return loop;
  // Split at the point farthest from the first one.
  let far = 0, best = -1;
  for (let i = 1; i < n; i++) {
    const d = (loop[i][0] - loop[0][0]) ** 2 + (loop[i][1] - loop[0][1]) ** 2;
    if (d > best) { best = d; far = i; }
  }
  const keep = new Uint8Array(n + 1);
  keep[0] = keep[far] = keep[n] = 1;
  const pt = (i) => loop[i % n];
  const stack = [[0, far], [far, n]];
  while (stack.length) {
    const [a, b] = stack.pop();
    const [ax, ay] = pt(a), [bx, by] = pt(b);
    const len = Math.hypot(bx - ax, by - ay) || 1e-9;
    let idx = -1, dmax = tol;
    for (let i = a + 1; i < b; i++) {
      const [px, py] = pt(i);
      const d = Math.abs((bx - ax) * (ay - py) - (ax - px) * (by - ay)) / len;
      if (d > dmax) { dmax = d; idx = i; }
    }
    if (idx >= 0) { keep[idx] = 1; stack.push([a, idx], [idx, b]); }
  }
  const out = [];
  for (let i = 0; i < n; i++) if (keep[i]) out.push(loop[i]);
  return out;
}

/// One `<path>` of the simplified outlines on the GRID, relative coordinates.
function outlinePath(loops) {
  let d = "";
  for (const loop of loops) {
    const pts = simplify(loop, TOLERANCE).map(([x, y]) => [Math.round(x * GRID), Math.round(y * GRID)]);
    if (pts.length < 3) continue;
    let [px, py] = pts[0];
    d += `M${px} ${py}`;
    for (const [x, y] of pts.slice(1)) {
      const dx = x - px, dy = y - py;
      d += `l${dx}${dy < 0 ? "" : " "}${dy}`;
      [px, py] = [x, y];
    }
    d += "z";
  }
  return d;
}

function alphaSilhouette(body, w, h) {
  const cov = coverage(body, w, h);
  fillHoles(cov);
  const d = outlinePath(traceLoops(cov));
  if (!d) return null;
  return { width: cov.width * GRID, height: cov.height * GRID, body: `<path d="${d}"/>` };
}

// ---- the library -------------------------------------------------------------

const records = [];
const versions = {};
for (const [set, pkgName] of BODY_SETS) {
  const { icons, emojiOf, aliasesOf, version } = loadSet(pkgName);
  versions[set] = version;
  for (const [name, icon] of Object.entries(icons.icons)) {
    records.push({
      name,
      set,
      keywords: keywordsOf(name, aliasesOf[name], emojiOf[name]),
      width: icon.width || icons.width || 16,
      height: icon.height || icons.height || 16,
      body: icon.body,
    });
  }
}
const kept = {};
for (const [set, pkgName] of ALPHA_SETS) {
  const { icons, emojiOf, aliasesOf, version } = loadSet(pkgName);
  versions[set] = version;
  const categoryOf = {};
  for (const [cat, names] of Object.entries(readJson(pkgName, "metadata.json").categories || {})) {
    for (const n of names) categoryOf[n] = cat;
  }
  kept[set] = 0;
  for (const [name, icon] of Object.entries(icons.icons)) {
    const keywords = keywordsOf(name, aliasesOf[name], emojiOf[name]);
    if (!keepColourIcon(name, categoryOf[name], keywords)) continue;
    const s = alphaSilhouette(icon.body, icon.width || icons.width || 16, icon.height || icons.height || 16);
    if (!s) continue;
    records.push({ name, set, keywords, ...s });
    kept[set]++;
  }
}
versions.emojilib = readJson("emojilib", "package.json").version;

mkdirSync(join(root, "assets"), { recursive: true });
const json = JSON.stringify({ versions, records });
const gz = gzipSync(json, { level: 9, mtime: 0 });
writeFileSync(join(root, "assets", "silhouettes.json.gz"), gz);
copyFileSync(join(nm, "emojilib", "LICENSE"), join(root, "assets", "LICENSE.emojilib"));
console.log(`traced alpha silhouettes kept: ${JSON.stringify(kept)}`);
console.log(`wrote assets/silhouettes.json.gz (${records.length} silhouettes, ${json.length} bytes before gzip, ${gz.length} after)`);
