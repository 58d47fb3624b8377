#!/usr/bin/env bash
# Fetches the Stanford bunny from the npm registry (package "bunny", public domain: positions and
# triangle cells as a JavaScript module) and converts it to OBJ, the bundled demo input.
# usage: scripts/fetch-bunny.sh OUT.obj
set -euo pipefail
out=$1
[ -s "$out" ] && exit 0
mkdir -p "$(dirname "$out")"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
curl -fsSL --retry 3 -o "$work/bunny.tgz" https://registry.npmjs.org/bunny/-/bunny-1.0.1.tgz
# The registry's published integrity hash (sha512) of bunny-1.0.1.tgz.
echo "2ac32def9e44d005588de52741e38fb55346b832e25a327a548a32cb02e6571e51e90962b8be404b45ff822f8e4430e50597ce683040a9da82bf95c0945f6d09  $work/bunny.tgz" |
  sha512sum --check --quiet
tar -xzf "$work/bunny.tgz" -C "$work" package/index.js
# index.js is two lines: exports.positions=[[x,y,z],...] and exports.cells=[[a,b,c],...] (0-based).
{
  echo "# Stanford bunny (Stanford 3D Scanning Repository), from the npm package 'bunny' 1.0.1"
  sed -n 's/^exports\.positions=\[\[\(.*\)\]\];\{0,1\}$/\1/p' "$work/package/index.js" |
    sed 's/\],\[/\n/g' | awk -F, '{ print "v", $1, $2, $3 }'
  sed -n 's/^exports\.cells=\[\[\(.*\)\]\];\{0,1\}$/\1/p' "$work/package/index.js" |
    sed 's/\],\[/\n/g' | awk -F, '{ print "f", $1 + 1, $2 + 1, $3 + 1 }'
} >"$work/bunny.obj"
vertices=$(grep -c '^v ' "$work/bunny.obj")
faces=$(grep -c '^f ' "$work/bunny.obj")
if [ "$vertices" -lt 1000 ] || [ "$faces" -lt 1000 ]; then
  echo "fetch-bunny: unexpected content ($vertices vertices, $faces faces)" >&2
  exit 2
fi
mv "$work/bunny.obj" "$out"
echo "fetch-bunny: $out ($vertices vertices, $faces triangles)"
