#!/usr/bin/env bash
# The bundled demo input: the Stanford bunny scan (bunny00.off, 37,706 vertices, 75,408
# triangles) from Debian's libcgal-demo package, installed from Debian's mirror when missing.
# usage: scripts/fetch-demo-mesh.sh OUT.off      (as root when the package must be installed)
set -euo pipefail
out=$1
[ -s "$out" ] && exit 0
archive=/usr/share/doc/libcgal-dev/data.tar.gz
if [ ! -f "$archive" ]; then
  echo "fetch-demo-mesh: installing libcgal-demo (Debian's CGAL sample data)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq --no-install-recommends libcgal-demo >/dev/null ||
    { apt-get update -qq && apt-get install -y -qq --no-install-recommends libcgal-demo >/dev/null; }
fi
mkdir -p "$(dirname "$out")"
tar -xzf "$archive" -O data/meshes/bunny00.off >"$out.part"
mv "$out.part" "$out"
echo "fetch-demo-mesh: $out (Stanford bunny, from $archive)"
