#!/usr/bin/env bash
# Copies the outline fonts Telligram ships into fonts/outline/, with their
# licences, from their Debian packages (installed here if missing). Run from
# anywhere; idempotent. The engine embeds the files (src/font/outline.rs).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
out="$root/fonts/outline"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
pkgs=(fonts-dejavu-core fonts-liberation2 fonts-league-spartan fonts-dancingscript fonts-ebgaramond)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
mkdir -p "$out"
# file in the package : shipped name : licence source
while IFS=: read -r src name lic; do
  install -m 644 "$src" "$out/$name"
  install -m 644 "$lic" "$out/LICENSE.${name%.*}"
done <<'LIST'
/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf:DejaVuSans.ttf:/usr/share/doc/fonts-dejavu-core/copyright
/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf:DejaVuSansMono.ttf:/usr/share/doc/fonts-dejavu-core/copyright
/usr/share/fonts/truetype/liberation2/LiberationSerif-Regular.ttf:LiberationSerif-Regular.ttf:/usr/share/doc/fonts-liberation2/copyright
/usr/share/fonts/opentype/league-spartan/LeagueSpartan-Black.otf:LeagueSpartan-Black.otf:/usr/share/doc/fonts-league-spartan/copyright
/usr/share/fonts/opentype/dancingscript/DancingScript-Regular.otf:DancingScript-Regular.otf:/usr/share/doc/fonts-dancingscript/copyright
/usr/share/fonts/opentype/ebgaramond/EBGaramond12-Regular.otf:EBGaramond12-Regular.otf:/usr/share/doc/fonts-ebgaramond/copyright
LIST
for p in "${pkgs[@]}"; do
  printf '%s %s\n' "$p" "$(dpkg-query -W -f='${Version}' "$p")"
done >"$out/VERSIONS"
echo "fonts written to $out"
