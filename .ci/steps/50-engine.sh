#!/usr/bin/env bash
# CI step: the Irrlicht engine test, headless. `make engine-test` installs libirrlicht-dev, xvfb,
# xauth and g++ with apt-get when they are missing, builds samples/irrlicht_flag against Debian's
# Irrlicht and runs it under xvfb-run with Burning's Video and the plain software driver: the flag
# in wind, then samples/scenes/cape.json with its colliders drawn by Irrlicht and checked.
set -euo pipefail
cd "$(dirname "$0")/../.."
export DEBIAN_FRONTEND=noninteractive
make BUILD=build/engine WERROR=1 engine-test
