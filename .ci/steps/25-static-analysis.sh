#!/usr/bin/env bash
# CI step: cppcheck and clang-tidy over src/ and adapters/ (configuration in .clang-tidy,
# tests/dist/cppcheck-suppressions.txt and tests/dist/clang-tidy-baseline.txt).
set -euo pipefail
cd "$(dirname "$0")/../.."
export DEBIAN_FRONTEND=noninteractive
need=""
command -v cppcheck >/dev/null || need="$need cppcheck"
command -v clang-tidy >/dev/null || need="$need clang-tidy"
if [ -n "$need" ]; then apt-get update -qq && apt-get install -y -qq $need >/dev/null; fi
# clang-tidy in float only here, to keep CI short: cppcheck checks both precisions' configurations.
TIDY_PRECISIONS=float make static-analysis
