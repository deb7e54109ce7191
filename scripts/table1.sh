#!/usr/bin/env bash
# Regenerates the README's Table 1 comparison: both cases x both origins x three figures of
# merit, at the paper's full size. Needs a release build (cargo build --release -p apps).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/snwfc
tmp=$(mktemp -d)
echo "| case | origin | side | FoM | phase (rad) | amplitude (rad) | f | initial | single pass | final point | final pixel | final disc | passes |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for case in airy-ring dark-ring; do
  for origin in corner centre; do
   for side in plus minus; do
    for fom in point pixel disc; do
      sed -e "s/^origin = \"corner\"/origin = \"$origin\"/; s/^figure_of_merit = \"pixel\"/figure_of_merit = \"$fom\"/; s/^side = \"plus\"/side = \"$side\"/" \
        configs/$case.toml > "$tmp/c.toml"
      "$bin" null --quiet --config "$tmp/c.toml" --out "$tmp/o" > /dev/null
      python3 - "$tmp/o/summary.json" "$case" "$origin" "$fom" "$side" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); case, origin, fom, side = sys.argv[2:6]
a = s["anti_speckle"]; f = s["final_contrast"]
print(f"| {case} | {origin} | {side} | {fom} | {a['phase_rad']:.3f} | {a['amplitude_rad']:.3f} | {s['fudge_factor']:.3f} | "
      f"{s['initial_contrast'][fom]:.2e} | {s['single_pass']['contrast'][fom]:.2e} | {f['point']:.2e} | "
      f"{f['pixel']:.2e} | {f['disc']:.2e} | {len(s['passes'])} |")
PY
    done
   done
  done
done
rm -rf "$tmp"
