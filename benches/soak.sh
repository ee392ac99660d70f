#!/usr/bin/env bash
# Soak: the built-in dam break for STEPS solver steps (default 100 000) on the CPU and on the
# GPU (lavapipe where no other adapter is), every guard checked at the end and the resident
# memory reported at the start (after frame 0) and at the end of each run. Not part of CI:
# 100 000 steps take hours on lavapipe. A short version: `benches/soak.sh 2000`.
#
#   benches/soak.sh [STEPS] [BACKENDS]     e.g. benches/soak.sh 100000 "cpu gpu"
#
# Guards: exit 0, not interrupted, every planned step taken and frame written, no particle
# outside the box or non-finite, the densest particle under 1.5 ρ0, and VmRSS at the end
# within 64 MiB of VmRSS after frame 0 (memory steady).
set -euo pipefail
steps=${1:-100000}
backends=${2:-cpu gpu}
root=$(cd "$(dirname "$0")/.." && pwd)
cargo build --release -p sph-cli --manifest-path "$root/Cargo.toml" >&2
sph="$root/target/release/sph"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

rss_kib() { awk '/^VmRSS:/ { print $2 }' "/proc/$1/status" 2>/dev/null || true; }

# The dam break's steps per frame at 60 fps, from the plan of a run of frame 0 only.
spf=$("$sph" run dam_break --backend cpu --frames 0 --out "$work/plan" |
    sed -n 's/.* fps: \([0-9]*\) steps per frame.*/\1/p')
frames=$(((steps + spf - 1) / spf))
echo "soak: dam_break, $spf steps per frame, $frames frames = $((frames * spf)) steps"

for backend in $backends; do
    out="$work/$backend"
    start=$(date +%s)
    "$sph" run dam_break --backend "$backend" --frames "$frames" --out "$out" \
        >"$work/$backend.log" 2>&1 &
    pid=$!
    first="" last=""
    while kill -0 "$pid" 2>/dev/null; do
        r=$(rss_kib "$pid")
        if [ -n "$r" ]; then
            last=$r
            [ -z "$first" ] && [ -e "$out/particles_0000.ply" ] && first=$r
        fi
        sleep 0.2
    done
    status=0
    wait "$pid" || status=$?
    wall=$(($(date +%s) - start))
    if [ "$status" -ne 0 ]; then
        echo "soak $backend: FAILED, exit $status"; tail -5 "$work/$backend.log"; exit 1
    fi
    python3 - "$out/summary.json" "$frames" "$spf" "${first:-0}" "${last:-0}" "$backend" "$wall" <<'PY'
import json, sys
path, frames, spf, first, last, backend, wall = sys.argv[1:]
s = json.load(open(path)); d = s["diagnostics"]
frames, spf, first, last = int(frames), int(spf), int(first), int(last)
checks = {
    "not interrupted": not s["interrupted"],
    "every step taken": s["steps"] == frames * spf,
    "every frame written": s["particle_files"] == frames + 1,
    "none outside the box": d["outside_box"] == 0,
    "none non-finite": d["non_finite"] == 0,
    "density under 1.5 rho0": d["density_max"] < 1500.0,
    "memory steady (end - start < 64 MiB)": last - first < 64 * 1024,
}
print(f"soak {backend}: {s['steps']} steps, {wall} s, VmRSS after frame 0 {first/1024:.1f} MiB, "
      f"at the end {last/1024:.1f} MiB; density max {d['density_max']:.1f}, v_max {d['v_max']:.3f} m/s")
bad = [k for k, ok in checks.items() if not ok]
for k in checks:
    print(f"  {'ok  ' if k not in bad else 'FAIL'} {k}")
sys.exit(1 if bad else 0)
PY
done
