#!/bin/sh
# Records the wander program in the ARIA office map: `serve --world --out --video` on a free
# port, the wander client for SECONDS of robot time, then Ctrl-C to serve, which writes
# OUT/wander.mp4 and OUT/robot-0/log.csv. Usage: examples/arcos-wander/record.sh [OUT] [SECONDS]
set -eu
OUT=${1:-runs/wander}
SECONDS_=${2:-60}
TL=${TRACKLAB:-build/tracklab}
PORT=${PORT:-18101}
mkdir -p "$OUT"
"$TL" serve --listen "127.0.0.1:$PORT" --world worlds/aria-office.yaml --speed 2 \
  --out "$OUT" --video "$OUT/wander.mp4" 2> "$OUT/serve.log" &
SERVE=$!
sleep 1
/usr/bin/python3 examples/arcos-wander/wander.py --port "$PORT" --seconds "$SECONDS_"
kill -INT "$SERVE"
wait "$SERVE" || true
tail -n 3 "$OUT/serve.log"
"$TL" plot "$OUT/robot-0" > /dev/null
echo "video: $OUT/wander.mp4, figures: $OUT/robot-0/xy.png"
