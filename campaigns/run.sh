#!/usr/bin/env bash
# Start or continue the long background runs of issue #43, each in the background at low priority, from the repository
# root with the venv active:  campaigns/run.sh [NAME ...]   (default: event_snn; e.g. event_snn baselines/depth_ann)
# NAME is a folder of campaigns/ whose `overrides` file holds the run's `esparkour distill` overrides, one a line, its
# hydra.run.dir among them. Each run continues from RUN/latest.pt when this machine kept it, else from the copy
# committed as campaigns/NAME/latest.pt, whichever has done more (phase-0 frames, then DAgger iterations); with
# neither, it starts from its overrides. Its output is appended to RUN.log and its pid written to RUN.pid.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -gt 0 ] || set -- event_snn
for name in "$@"; do
  file=campaigns/$name/overrides
  [ -f "$file" ] || { echo "campaigns/run.sh: no $file (runs: $(cd campaigns && ls -d */overrides */*/overrides 2>/dev/null | xargs -n1 dirname | tr '\n' ' '))" >&2; exit 2; }
  mapfile -t overrides < <(grep -v '^\s*$' "$file")
  run=$(printf '%s\n' "${overrides[@]}" | sed -n 's/^hydra\.run\.dir=//p')
  [ -n "$run" ] || { echo "campaigns/run.sh: $file names no hydra.run.dir" >&2; exit 2; }
  newest=$(python - "$run/latest.pt" "campaigns/$name/latest.pt" <<'PY'
import sys, torch
best, done = "", -1
for path in sys.argv[1:]:
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except (OSError, RuntimeError, EOFError):
        continue
    made = payload.get("pretrain_state", {}).get("counters", {}).get("frames", 0) + 10**9 * (payload["iter"] + 1)
    if made > done:
        best, done = path, made
print(best)
PY
  )
  mkdir -p "$run"
  if [ -n "$newest" ]; then
    [ "$newest" = "$run/latest.pt" ] || cp "campaigns/$name/latest.pt" "$run/latest.pt"
    kept=()
    for o in "${overrides[@]}"; do [[ $o == checkpoint=* ]] || kept+=("$o"); done
    overrides=("${kept[@]}" "checkpoint=$run/latest.pt")
  fi
  echo "$name: ${newest:-a new run}" >&2
  nohup nice -n 10 esparkour distill "${overrides[@]}" >> "$run.log" 2>&1 &
  echo $! > "$run.pid"
  echo "$name: pid $(cat "$run.pid"), log $run.log" >&2
done
