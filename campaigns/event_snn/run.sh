#!/usr/bin/env bash
# The event_snn distillation campaign (issue #43): start it, or continue it from its newest checkpoint, in the
# background at low priority. Run from the repository root with the venv active: campaigns/event_snn/run.sh
# It continues from runs/campaign/event_snn/latest.pt when this machine kept it, else from the copy committed beside
# this script (campaigns/event_snn/latest.pt), whichever has made more phase-0 frames; with neither, it starts anew.
set -euo pipefail
cd "$(dirname "$0")/../.."
RUN=runs/campaign/event_snn
RECIPE=(teacher=models/teacher/model.pt seed=1 threads=2 sim.nthread=2 lighting=randomized student.scan_raised_class=true
        distill.pretrain_frames=4000000 distill.pretrain_reuse=1 'distill.pretrain_milestones=[400000,1000000,2000000,4000000]'
        distill.pretrain_report_every=100000 hydra.run.dir=$RUN)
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
