#!/usr/bin/env bash
# Measures the explorer from the outside: redraw rate while the solver runs flat out and the
# latency from a key press to its effect on screen, at dx = L/80 for the dam break.
# Usage: scripts/tui_measure.sh [COLS ROWS]   (needs tmux and target/release/sphlab)
set -euo pipefail
cols=${1:-80}; rows=${2:-24}
log=$(mktemp); sock="sphlab-measure-$$"
trap 'tmux -L "$sock" kill-server 2>/dev/null || true; rm -f "$log"' EXIT
tmux -L "$sock" new-session -d -x "$cols" -y "$rows" -s m -c "$(dirname "$0")/.." \
  "env SPHLAB_TUI_LOG=$log target/release/sphlab tui dam_break; sleep 1"
sleep 2
tmux -L "$sock" send-keys -t m + ; sleep 1.5
tmux -L "$sock" send-keys -t m + ; sleep 1.5   # dx = L/80 = 1.825 mm
: > "$log"                                      # measure the L/80 run only
sleep 5                                         # running flat out
for _ in 1 2 3 4 5 6 7 8 9 10; do tmux -L "$sock" send-keys -t m Space; sleep 0.4; done
tmux -L "$sock" capture-pane -p -t m
tmux -L "$sock" send-keys -t m q
python3 - "$log" <<'PY'
import statistics, sys
lines = open(sys.argv[1]).read().split("\n")
frames = [l.split() for l in lines if l.startswith("frame") and l.endswith("Running")]
t = [float(f[1]) for f in frames]
gaps = [b - a for a, b in zip(t, t[1:]) if b - a < 500]
draw = [float(f[3]) for f in frames]
lat = [float(l.split()[-1]) for l in lines if l.startswith("key")]
print(f"running: {len(frames)} frames, median gap {statistics.median(gaps):.1f} ms "
      f"({1000 / statistics.median(gaps):.0f} fps), p95 gap {sorted(gaps)[int(.95 * len(gaps))]:.1f} ms, "
      f"draw median {statistics.median(draw):.1f} ms, max {max(draw):.1f} ms")
print(f"key→effect latency over {len(lat)} presses: median {statistics.median(lat):.1f} ms, "
      f"max {max(lat):.1f} ms")
PY
