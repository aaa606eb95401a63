#!/usr/bin/env bash
# The live view alone: the stack's topics in Foxglove (or Lichtblick) while any run goes on.
#   scripts/view.sh [--host ADDR] [--port N] [--thin N] [--namespace NS]
# Open Foxglove, "Open connection", Foxglove WebSocket, ws://127.0.0.1:8765; the layouts in
# ros2_ws/src/suspension_bringup/layouts/ show the estimates, tyre loads, deflections and forces.
# Default 127.0.0.1: this host only. Another address exposes the stream, unauthenticated, to
# that network (the README's "Live view" says how to reach a remote machine over SSH instead).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
host=127.0.0.1 port=8765 thin=10 ns=""
while [ $# -gt 0 ]; do
  case "$1" in
    --host) host="$2"; shift 2 ;;
    --port) port="$2"; shift 2 ;;
    --thin) thin="$2"; shift 2 ;;
    --namespace) ns="$2"; shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "view.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
if [ "$host" != 127.0.0.1 ] && [ "$host" != localhost ]; then
  echo "view.sh: warning: listening on $host: anyone who reaches it can watch the run (no authentication)" >&2
fi
bash "$ROOT/scripts/setup.sh" >/dev/null
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
args=(--ros-args -p "host:=$host" -p "port:=$port" -p "thin:=$thin")
[ -n "$ns" ] && args+=(-r "__ns:=/${ns#/}")
# On the CPUs of the observers (run_scenario.sh's --pin auto keeps the first one for plant and controller).
pin=()
if command -v taskset >/dev/null 2>&1 && [ "$(nproc)" -ge 2 ]; then pin=(taskset -c "1-$(( $(nproc) - 1 ))"); fi
exec "${pin[@]}" python -m suspension_bringup.live_view "${args[@]}"
