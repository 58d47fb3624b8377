#!/usr/bin/env bash
# Runs normalkit and the libraries people use instead side by side, and writes
# docs/benchmarks.md from what it measured.
#
#   scripts/bench-peers.sh [--quick] [--no-install]
#
#   --quick       the 1.3 M sphere only, 3 runs: checks the pipeline in a minute or two
#   --no-install  do not call scripts/install-peers.sh (a peer that is missing is then skipped)
#   environment:  NK_BENCH_BUILD (default build-bench), NK_BENCH_RUNS (default 5),
#                 NK_BENCH_OUT (default docs/benchmarks.md)
#
# Steps: install what is missing; build bench/peers in its own build folder; make the mesh set
# once (bench/peers/make_meshes.cpp); run the floor, normalkit and each peer on the same mesh
# files, one program at a time (the machine has two cores and other work on it, so nothing
# runs beside a measurement); the file-to-file comparison under /usr/bin/time -v; then the
# report (bench/peers/report.cpp) after the hand-written intro (bench/peers/benchmarks-intro.md).
# A program that fails or runs past its time limit is listed under "Not run" and the rest goes on.
# The whole run takes about a quarter of an hour on the 2-core machine.
set -uo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${NK_BENCH_BUILD:-$root/build-bench}
runs=${NK_BENCH_RUNS:-5}
out=${NK_BENCH_OUT:-$root/docs/benchmarks.md}
scan=$root/../shared/data/meshes/refined_elephant.off
quick=0
install=1
for a in "$@"; do
  case $a in
    --quick) quick=1; runs=3 ;;
    --no-install) install=0 ;;
    *) echo "usage: $0 [--quick] [--no-install]" >&2; exit 1 ;;
  esac
done

log=$build/bench-peers.log
results=$build/peers-results.tsv
data=$build/peers-data
peers=$build/peers
say() { echo "bench-peers: $*" >&2; }

# ---- 1. peers and build -------------------------------------------------------------------
if ((install)); then bash "$root/scripts/install-peers.sh" || say "install-peers failed; going on with what is there"; fi

mkdir -p "$build"
: >"$log"
say "configuring and building in $build (log: $log)"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DNK_BUILD_BENCH=ON -DNK_BUILD_PEERS=ON \
  -DNK_BUILD_TESTS=OFF >>"$log" 2>&1 || { say "cmake failed, see $log"; exit 2; }
# Each target on its own, so that one that does not compile (normalkit's core while it is being
# written, say) leaves the others usable.
for target in nk_peer_meshes nk_peer_floor nk_peer_report nk_peer_normalkit nk_peer_openmesh nk_peer_cgal \
  nk_peer_open3d nk_peer_open3d_ply nk_peer_assimp normalkit; do
  cmake --build "$build" --target "$target" -j 2 >>"$log" 2>&1 || say "target $target did not build"
done
[[ -x $peers/nk_peer_meshes && -x $peers/nk_peer_report ]] || { say "the mesh maker or the report did not build"; exit 2; }

# three.js into a folder of the build tree, not globally; the script goes beside it so that
# `import 'three'` resolves there.
node_dir=$build/peers-node
if command -v node >/dev/null && command -v npm >/dev/null; then
  mkdir -p "$node_dir"
  [[ -f $node_dir/package.json ]] || echo '{"name":"nk-peers-node","private":true,"type":"module"}' >"$node_dir/package.json"
  [[ -d $node_dir/node_modules/three ]] || npm install --prefix "$node_dir" --no-audit --no-fund three >>"$log" 2>&1 ||
    say "npm install three failed"
  cp "$root/bench/peers/three_peer.mjs" "$node_dir/"
fi

# ---- 2. the meshes ----------------------------------------------------------------------
say "making the meshes in $data (kept between runs)"
"$peers/nk_peer_meshes" "$data" "$scan" 2>>"$log" || { say "making the meshes failed, see $log"; exit 2; }
scan_raw=$(ls "$data"/refined_elephant-*.raw | head -n 1)
if ((quick)); then
  meshes=("$data/sphere-1.3M.raw")
  small_meshes=("${meshes[@]}")
  ply_mesh=
else
  meshes=("$data/sphere-1.3M.raw" "$data/sphere-5.2M.raw" "$data/sphere-5.2M-shuffled.raw" "$data/sphere-21M.raw" "$scan_raw")
  # The meshes on which normalkit measures every weighting; on the others area, angle, uniform
  # (the full sweep on all five takes longer than all the peers together).
  small_meshes=("$data/sphere-1.3M.raw" "$data/sphere-5.2M.raw")
  ply_mesh=$data/sphere-5.2M.ply
fi

# ---- 3. the measurements ----------------------------------------------------------------
: >"$results"
{
  printf 'machine\tCPU\t%s\n' "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
  printf 'machine\tCPU details\t%s\n' "$(awk -F': ' '/^cache size/ && !c {c = $2} /^flags/ && !f {f = ($2 ~ /avx512f/) ? "AVX-512" : "no AVX-512"} END {print "cache size " c " (as /proc/cpuinfo gives it), " f}' /proc/cpuinfo)"
  printf 'machine\tlogical CPUs\t%s (the "threads" column is how many a program was allowed to use)\n' "$(nproc)"
  printf 'machine\tmemory\t%s GiB\n' "$(awk '/MemTotal/ {printf "%.0f", $2 / 1048576}' /proc/meminfo)"
  printf 'machine\tsystem\t%s, kernel %s\n' "$(. /etc/os-release && echo "$PRETTY_NAME")" "$(uname -r)"
  printf 'machine\tcompiler\t%s, -O3 -march=native (CMake Release, NK_NATIVE)\n' "$(g++ --version | head -n 1)"
  printf 'machine\tload average at start\t%s (other engineers compile on this machine: medians, and ratios from one run)\n' \
    "$(cut -d' ' -f1-3 /proc/loadavg)"
  for p in libopen3d-dev libopenmesh-dev libcgal-dev libassimp-dev libtbb-dev; do
    v=$(dpkg-query -W -f='${Version}' "$p" 2>/dev/null) && printf 'machine\t%s\t%s\n' "$p" "$v"
  done
  command -v node >/dev/null && printf 'machine\tnode\t%s\n' "$(node --version)"
  [[ -f $node_dir/node_modules/three/package.json ]] &&
    printf 'machine\tthree (npm)\t%s\n' "$(sed -n 's/.*"version": *"\([^"]*\)".*/\1/p' "$node_dir/node_modules/three/package.json")"
  printf 'machine\truns per measurement\t%s (median reported)\n' "$runs"
} >>"$results"

# run LABEL SECONDS PROGRAM ARGS...: result lines go to the results, everything else to the log.
run() {
  local label=$1 seconds=$2
  shift 2
  if ! command -v "$1" >/dev/null; then
    printf 'skip\t%s\t%s\n' "$label" "not built (library not installed, or a compile error: see $(basename "$log"))" >>"$results"
    say "$label: not built, skipped"
    return
  fi
  say "$label ..."
  local start=$SECONDS tmp
  tmp=$(mktemp)
  timeout "$seconds" "$@" >"$tmp" 2>>"$log"
  local status=$?
  grep '^result' "$tmp" >>"$results"
  grep -v '^result' "$tmp" >>"$log"
  rm -f "$tmp"
  if ((status == 124)); then
    printf 'skip\t%s\t%s\n' "$label" "stopped after the time limit of $seconds s (rows it finished are in the tables)" >>"$results"
  elif ((status != 0)); then
    printf 'skip\t%s\t%s\n' "$label" "exited with status $status (see $(basename "$log"))" >>"$results"
  fi
  say "$label: $((SECONDS - start)) s"
}

run floor 120 "$peers/nk_peer_floor" --runs $((runs * 3)) "${meshes[@]}"
run normalkit 900 "$peers/nk_peer_normalkit" --runs "$runs" "${small_meshes[@]}"
if ((!quick)); then
  run "normalkit (large and shuffled)" 900 "$peers/nk_peer_normalkit" --runs "$runs" --full-max-triangles 0 \
    "$data/sphere-5.2M-shuffled.raw" "$data/sphere-21M.raw" "$scan_raw"
fi
run "Open3D" 600 "$peers/nk_peer_open3d" --runs "$runs" "${meshes[@]}"
run "OpenMesh" 600 "$peers/nk_peer_openmesh" --runs "$runs" "${meshes[@]}"
run "CGAL" 900 "$peers/nk_peer_cgal" --runs "$runs" "${meshes[@]}"
run "assimp" 900 "$peers/nk_peer_assimp" --runs "$runs" --soup-max-triangles 1500000 \
  --indexed-max-triangles 6000000 "${meshes[@]}"
if [[ -f $node_dir/three_peer.mjs && -d $node_dir/node_modules/three ]]; then
  run "three.js" 900 node --max-old-space-size=16384 "$node_dir/three_peer.mjs" --runs "$runs" \
    --creased-max-triangles 6000000 "${meshes[@]}"
else
  printf 'skip\tthree.js\tnode or npm missing, or npm install three failed\n' >>"$results"
fi

# ---- 4. file to file -----------------------------------------------------------------------
# time_file TOOL NOTE PROGRAM ARGS...: three runs under /usr/bin/time -v; wall time and peak RSS.
time_file() {
  local tool=$1 note=$2
  shift 2
  say "file to file: $tool ..."
  for _ in 1 2 3; do
    local tmp
    tmp=$(mktemp)
    if ! /usr/bin/time -v "$@" >"$tmp.out" 2>"$tmp"; then
      printf 'skip\tfile to file: %s\t%s\n' "$tool" "failed: $(grep -v '^\s' "$tmp" | tail -n 1)" >>"$results"
      cat "$tmp" >>"$log"
      rm -f "$tmp" "$tmp.out"
      return
    fi
    local wall rss
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, t, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + t[i]; print s}' "$tmp")
    rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$tmp")
    printf 'file\t%s\t%s\t%s\t%s\n' "$tool" "$wall" "$rss" "$note" >>"$results"
    grep '^phase' "$tmp.out" | tail -n 1 >>"$results"
    rm -f "$tmp" "$tmp.out"
  done
}

if [[ -n $ply_mesh ]]; then
  if [[ ! -x /usr/bin/time ]]; then
    printf 'skip\tfile to file\t/usr/bin/time missing (Debian package time)\n' >>"$results"
  else
    if [[ -x $peers/nk_peer_open3d_ply ]]; then
      time_file "Open3D 0.16 (ReadTriangleMesh, ComputeVertexNormals, WriteTriangleMesh)" \
        "area weighting; writes normals as double" "$peers/nk_peer_open3d_ply" "$ply_mesh" "$build/o3d-out.ply"
    else
      printf 'skip\tfile to file: Open3D\tnot built\n' >>"$results"
    fi
    cli=$build/normalkit
    [[ -x $cli ]] || cli=$root/build/normalkit
    if [[ -x $cli ]]; then
      time_file "normalkit normals --weighting area" "area weighting, all threads" \
        "$cli" normals "$ply_mesh" -o "$build/nk-out-area.ply" --weighting area
      time_file "normalkit normals (default: angle)" "angle weighting, all threads" \
        "$cli" normals "$ply_mesh" -o "$build/nk-out.ply"
    else
      printf 'skip\tfile to file: normalkit CLI\tbuild/normalkit not built yet\n' >>"$results"
    fi
    rm -f "$build/o3d-out.ply" "$build/nk-out-area.ply" "$build/nk-out.ply"
  fi
fi

# ---- 5. the page ------------------------------------------------------------------------
say "writing $out"
tables=$(mktemp)
if ! "$peers/nk_peer_report" "$results" >"$tables"; then say "report failed"; exit 2; fi
mkdir -p "$(dirname "$out")"
{
  cat "$root/bench/peers/benchmarks-intro.md"
  echo
  echo "<!-- Everything below was generated by scripts/bench-peers.sh; edit bench/peers/benchmarks-intro.md for the text above. -->"
  echo
  echo "# Measured"
  echo
  echo "Generated by \`scripts/bench-peers.sh$( ((quick)) && echo ' --quick')\` on $(date -u '+%Y-%m-%d %H:%M UTC')."
  echo
  cat "$tables"
} >"$out"
rm -f "$tables"
say "done: $out"
