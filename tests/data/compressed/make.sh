#!/usr/bin/env bash
# Makes the compressed copies of the shared meshes in this folder with glTF-Transform's CLI from
# the npm registry, at its default options (Draco: edgebreaker, 14-bit positions, 10-bit normals,
# 12-bit texture coordinates; meshopt: EXT_meshopt_compression over KHR_mesh_quantization;
# quantize: KHR_mesh_quantization alone). bake/tests/compressed_sources.rs reads them.
#   tests/data/compressed/make.sh      (needs Node.js and npm)
set -euo pipefail
cd "$(dirname "$0")"
gt=(npx --yes @gltf-transform/cli@4.5.1)
for m in bunny_38k fandisk 2CylinderEngine box_textured suzanne_seams; do
  "${gt[@]}" draco "../meshes/$m.glb" "$m.draco.glb"
  "${gt[@]}" meshopt "../meshes/$m.glb" "$m.meshopt.glb"
done
for m in fandisk box_textured; do
  "${gt[@]}" quantize "../meshes/$m.glb" "$m.quantize.glb"
done
