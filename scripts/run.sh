#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the main job: a
# closed-loop DynoJEPP run (directed factors) of the head-on dynamic scenario
# (experiment 3), which prints its summary and writes its picture, summary
# JSON, per-step CSV and TUM trajectories to OUT_DIR (default ./out). Then the
# paper's toy example (cheap) as a second step. Extra arguments go to
# dynojepp_sim (e.g. --scenario exp04_crossing --config decoupled).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
dynojepp_install_packages
dynojepp_build
OUT_DIR=${OUT_DIR:-$DYNOJEPP_ROOT/out}
mkdir -p "$OUT_DIR"
"$BUILD_DIR/bin/dynojepp_sim" --scenario=exp03_head_on --config=directed \
  --out_dir="$OUT_DIR" "$@"
"$BUILD_DIR/bin/dynojepp_toy" --out_dir="$OUT_DIR" --summary="$OUT_DIR/toy_summary.json"
