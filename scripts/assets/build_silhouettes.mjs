// Builds assets/silhouettes.json.gz, the closed-form prior's silhouette library,
// from two open icon sets and emoji keywords:
//   @iconify-json/game-icons                 (CC BY 3.0, game-icons.net authors)
//   @iconify-json/fluent-emoji-high-contrast (MIT, Microsoft)
//   emojilib                                 (MIT) keywords for the emoji icons
// Each record: { name, set, keywords, width, height, body } where body is the
// icon's SVG inner markup. The engine rasterises them (src/library/).
import { readFileSync, writeFileSync, copyFileSync, mkdirSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { gzipSync } from "node:zlib";

const here = dirname(fileURLToPath(import.meta.url));
const root = join(here, "..", "..");
const nm = join(here, "node_modules");
const readJson = (...p) => JSON.parse(readFileSync(join(nm, ...p), "utf8"));

const emojilib = readJson("emojilib", "dist", "emoji-en-US.json");
const words = (name) => name.toLowerCase().split(/[-_\s]+/).filter(Boolean);

const records = [];
const versions = {};
for (const [set, pkgName] of [["game-icons", "@iconify-json/game-icons"], ["fluent-emoji-high-contrast", "@iconify-json/fluent-emoji-high-contrast"]]) {
  const icons = readJson(pkgName, "icons.json");
  versions[set] = readJson(pkgName, "package.json").version;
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
  for (const [name, icon] of Object.entries(icons.icons)) {
    const kw = new Set([name.toLowerCase(), ...words(name)]);
    for (const a of aliasesOf[name] || []) { kw.add(a.toLowerCase()); words(a).forEach((w) => kw.add(w)); }
    const e = emojiOf[name];
    if (e && emojilib[e]) for (const k of emojilib[e]) { kw.add(k.toLowerCase().replace(/_/g, "-")); words(k).forEach((w) => kw.add(w)); }
    records.push({
      name,
      set,
      keywords: [...kw].sort(),
      width: icon.width || icons.width || 16,
      height: icon.height || icons.height || 16,
      body: icon.body,
    });
  }
}
versions.emojilib = readJson("emojilib", "package.json").version;

mkdirSync(join(root, "assets"), { recursive: true });
const json = JSON.stringify({ versions, records });
writeFileSync(join(root, "assets", "silhouettes.json.gz"), gzipSync(json, { level: 9, mtime: 0 }));
copyFileSync(join(nm, "emojilib", "LICENSE"), join(root, "assets", "LICENSE.emojilib"));
console.log(`wrote assets/silhouettes.json.gz (${records.length} silhouettes, ${json.length} bytes before gzip)`);
