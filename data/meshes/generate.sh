#!/usr/bin/env bash
# Regenerates every shipped mesh in this folder with the tessera_mesh tool (tools/tessera_mesh.cpp):
#   data/meshes/generate.sh build/bin/tessera_mesh
# The output is deterministic: running it on an unchanged tool leaves the files byte-identical.
set -euo pipefail
tool=$(realpath "${1:?usage: generate.sh path/to/tessera_mesh}")
cd "$(dirname "$0")"
"$tool" beam --size 0.1 0.02 0.02 --cells 20 4 4 -o beam.msh
"$tool" box --size 0.04 0.04 0.02 --cells 8 8 4 -o soft_block.msh
"$tool" cavity -o uterus_cavity.msh
"$tool" polyp --on-cavity 0.6 0 -o polyp.msh
for f in beam.msh soft_block.msh uterus_cavity.msh polyp.msh; do "$tool" info "$f"; done
