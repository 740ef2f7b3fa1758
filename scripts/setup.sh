#!/usr/bin/env bash
# Idempotent set-up for Telligram on Debian 12 (x86_64, as root or with sudo):
#   1. Debian packages the build, the tests and the app need;
#   2. libtorch from the PyPI wheel torch==$TORCH_VERSION, in a virtual env kept in a
#      per-user cache keyed by version (so fresh clones and CI reuse it), linked into
#      the checkout as .venv and .libtorch (both git-ignored);
#   3. the build (release binaries, optional).
# (scripts/export_prior.py makes its own environment for exporting neural priors; the
# test suite prepares it, since its tests export a tiny one.)
# Fast when everything is already there. Usage: scripts/setup.sh [--no-build]
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TORCH_VERSION=2.13.0
CACHE=${XDG_CACHE_HOME:-$HOME/.cache}/telligram
VENV=$CACHE/torch-$TORCH_VERSION
BUILD=1
[ "${1:-}" = "--no-build" ] && BUILD=0

say() { printf '[setup] %s\n' "$*" >&2; }

# --- 1. Debian packages --------------------------------------------------------
# build: g++ (libtorch's C++ wrapper), pkg-config; libtorch venv: python3-venv;
# app and its screenshot: X/Wayland client libraries, lavapipe Vulkan, Xvfb, and
# xdotool for the real-window test;
# readability scorer training: open fonts; the quality benchmark (scripts/eval.py):
# Tesseract, the independent OCR it measures with, and Pillow for its contact sheet.
PACKAGES=(ca-certificates g++ pkg-config python3 python3-venv python3-pip
  libxkbcommon-x11-0 libxkbcommon0 libwayland-client0 libx11-6 libxcursor1 libxi6 libxrandr2
  libvulkan1 mesa-vulkan-drivers xvfb xauth xdotool
  fonts-dejavu-core fonts-liberation fonts-freefont-ttf fonts-noto-core fonts-urw-base35
  tesseract-ocr tesseract-ocr-eng python3-pil)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing Debian packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# --- Rust toolchain --------------------------------------------------------------
if ! command -v cargo >/dev/null 2>&1; then
  [ -x "$HOME/.cargo/bin/cargo" ] && export PATH="$HOME/.cargo/bin:$PATH"
fi
if ! command -v cargo >/dev/null 2>&1; then
  say "error: no Rust toolchain (cargo) on PATH. Install Rust 1.85 or newer with rustup, then run this again."
  exit 1
fi

# --- 2. libtorch from PyPI -------------------------------------------------------
PY=${PYTHON:-python3}
if [ ! -f "$VENV/.complete" ]; then
  say "installing torch==$TORCH_VERSION (libtorch) into $VENV (a few GB, once per machine)"
  rm -rf "$VENV"
  mkdir -p "$CACHE"
  "$PY" -m venv "$VENV"
  "$VENV/bin/python" -m pip install -q --upgrade pip
  "$VENV/bin/python" -m pip install -q "torch==$TORCH_VERSION"
  touch "$VENV/.complete"
fi
TORCH_DIR=$("$VENV/bin/python" -c 'import importlib.util, os; print(os.path.dirname(importlib.util.find_spec("torch").origin))')
[ -f "$TORCH_DIR/lib/libtorch_cpu.so" ] || { say "error: $TORCH_DIR has no libtorch_cpu.so; delete $VENV and run again"; exit 1; }
ln -sfn "$VENV" "$ROOT/.venv"
ln -sfn "$TORCH_DIR" "$ROOT/.libtorch"

# --- 3. the build ------------------------------------------------------------------
if [ "$BUILD" = 1 ]; then
  say "building (cargo build --release)"
  (cd "$ROOT" && cargo build --release --quiet --workspace --bins)
fi
