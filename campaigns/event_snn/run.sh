#!/usr/bin/env bash
# The event_snn distillation campaign (issue #43): start it, or continue it from its newest checkpoint, in the
# background at low priority. Run from the repository root with the venv active: campaigns/event_snn/run.sh
# It continues from runs/campaign/event_snn/latest.pt when this machine kept it, else from the copy committed beside
# this script (campaigns/event_snn/latest.pt), whichever has made more phase-0 frames; with neither, it starts anew.
set -euo pipefail
cd "$(dirname "$0")/../.."
RUN=runs/campaign/event_snn
# conf/recipe/event_snn_campaign.yaml: the overrides it started with, which compose the same config (tests/test_recipes.py)
RECIPE=(recipe=event_snn_campaign hydra.run.dir=$RUN)
newest=$(python - "$RUN/latest.pt" campaigns/event_snn/latest.pt <<'PY'
import sys, torch
best, frames = "", -1
for path in sys.argv[1:]:
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except (OSError, RuntimeError, EOFError):
        continue
    made = payload.get("pretrain_state", {}).get("counters", {}).get("frames", 0) + 10**9 * (payload["iter"] + 1)
    if made > frames:
        best, frames = path, made
print(best)
PY
)
mkdir -p "$RUN"
if [ -n "$newest" ]; then
  [ "$newest" = "$RUN/latest.pt" ] || cp campaigns/event_snn/latest.pt "$RUN/latest.pt"
  RECIPE+=(checkpoint=$RUN/latest.pt)
fi
echo "campaign: ${newest:-a new run}" >&2
nohup nice -n 10 esparkour distill "${RECIPE[@]}" >> "$RUN.log" 2>&1 &
echo $! > "$RUN.pid"
echo "campaign: pid $(cat "$RUN.pid"), log $RUN.log" >&2
