#!/usr/bin/env bash
# The whole test suite: set-up (idempotent), formatting, clippy with warnings
# denied, then every test of the workspace (release profile, shared with the
# build that scripts/setup.sh makes).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
scripts/setup.sh --no-build
# The neural-prior tests export a tiny random UNet: the export script's own
# environment (diffusers; torch shared with the libtorch one), idempotent.
python3 scripts/export_prior.py setup
[ -x "$HOME/.cargo/bin/cargo" ] && export PATH="$HOME/.cargo/bin:$PATH"
echo "[test] cargo fmt --check" >&2
cargo fmt --all --check
echo "[test] cargo clippy (warnings denied)" >&2
cargo clippy --workspace --all-targets --release --quiet -- -D warnings
echo "[test] cargo test" >&2
cargo test --workspace --release
