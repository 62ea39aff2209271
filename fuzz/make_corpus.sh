#!/usr/bin/env bash
# Seeds fuzz/corpus/import from the shared sample models and the hostile files that
# crates/gltf/tests/{broken,warnings,images}.rs build (errors, tolerated spec violations,
# oversized images). Run from the repository root: bash fuzz/make_corpus.sh
set -euo pipefail
out=fuzz/corpus/import
mkdir -p "$out"
models=../shared/models
for f in "$models"/*/*.glb; do
    cp "$f" "$out/$(basename "$f")"
    # The same model as "JSON NUL BIN", the split form the target wraps into a GLB.
    python3 - "$f" "$out/split-$(basename "$f" .glb)" <<'PY'
import struct, sys
d = open(sys.argv[1], 'rb').read()
jl = struct.unpack_from('<I', d, 12)[0]
js = d[20:20 + jl]
rest = d[20 + jl:]
bn = rest[8:8 + struct.unpack_from('<I', rest, 0)[0]] if len(rest) >= 8 else b''
open(sys.argv[2], 'wb').write(js + b'\0' + bn)
PY
done
for f in "$models"/*/*.gltf; do
    cp "$f" "$out/$(basename "$f")"
done
# Big seeds (textured models) make every run slow; the small ones cover the same paths.
find "$out" -size +256k -delete
PUPPETRY_GLTF_CORPUS_OUT="$PWD/$out" cargo test -q -p puppetry-gltf \
    --test broken --test warnings --test images >/dev/null
# The generated seeds over the size limit too (the 2048² image case).
find "$out" -size +256k -delete
ls "$out" | wc -l
