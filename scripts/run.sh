#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the main job. Output
# (summary JSON and pictures) goes to OUT_DIR (default ./out).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
dynojepp_install_packages
dynojepp_build
OUT_DIR=${OUT_DIR:-$DYNOJEPP_ROOT/out}
mkdir -p "$OUT_DIR"
"$BUILD_DIR/bin/dynojepp_toy" --out_dir="$OUT_DIR" --summary="$OUT_DIR/toy_summary.json" "$@"
