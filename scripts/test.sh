#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the whole test suite.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
dynojepp_install_packages
dynojepp_build
cd "$BUILD_DIR"
ctest --output-on-failure -j "$JOBS" "$@"
