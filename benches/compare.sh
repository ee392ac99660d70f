#!/usr/bin/env bash
# Before/after: times two `sph` binaries on the same machine in one run, alternating which goes
# first, so load drifts hit both alike. Prints one table row per run and the fastest of each.
#   benches/compare.sh BEFORE_BIN AFTER_BIN [ROUNDS] [-- sph bench arguments]
# Defaults: 3 rounds of `bench --backend gpu --particles 16384 --steps 50 --json`.
# The arguments must include --json (the table reads ms_per_step, ms_per_step_untimed, passes).
set -euo pipefail
before=$1; after=$2; rounds=${3:-3}
shift $(( $# < 3 ? $# : 3 ))
[ "${1:-}" = "--" ] && shift
args=("$@")
[ ${#args[@]} -gt 0 ] || args=(bench --backend gpu --particles 16384 --steps 50 --json)
export NODEVICE_SELECT=1
out=$(mktemp -d)
for r in $(seq 1 "$rounds"); do
  if [ $((r % 2)) -eq 1 ]; then order="before after"; else order="after before"; fi
  for which in $order; do
    bin=$before; [ "$which" = after ] && bin=$after
    "$bin" "${args[@]}" 2>/dev/null | tail -1 > "$out/$which.$r.json"
  done
done
python3 - "$out" "$rounds" <<'PY'
import json, sys, os
out, rounds = sys.argv[1], int(sys.argv[2])
runs = {w: [json.load(open(os.path.join(out, f"{w}.{r}.json"))) for r in range(1, rounds + 1)]
        for w in ("before", "after")}
first = runs["before"][0]
print(f"{first['backend']} on {first['adapter']}, {first['particles']} particles, {first['steps']} steps")
passes = list(dict.fromkeys(k for w in runs for j in runs[w] for k in j["passes"]))
print("| binary | round | ms/step timed | ms/step untimed | " + " | ".join(passes) + " |")
print("|---|---:|---:|---:|" + "---:|" * len(passes))
for w in ("before", "after"):
    for r, j in enumerate(runs[w], 1):
        un = j.get("ms_per_step_untimed")
        un = f"{un:.3f}" if un is not None else "–"
        print(f"| {w} | {r} | {j['ms_per_step']:.3f} | {un} | "
              + " | ".join(f"{j['passes'][p]:.3f}" if p in j["passes"] else "–" for p in passes) + " |")
for w in ("before", "after"):
    best = min(j["ms_per_step"] for j in runs[w])
    print(f"fastest {w}: {best:.3f} ms/step timed")
PY
rm -rf "$out"
