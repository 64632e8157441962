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
# Wait for the port, not a guess: serve logs "listening on" once it is bound (10 s at most).
i=0
until grep -q "listening on" "$OUT/serve.log" 2>/dev/null; do
  i=$((i + 1))
  if [ "$i" -gt 100 ] || ! kill -0 "$SERVE" 2>/dev/null; then
    cat "$OUT/serve.log" >&2
    echo "record.sh: serve did not start listening" >&2
    exit 1
  fi
  sleep 0.1
done
/usr/bin/python3 examples/arcos-wander/wander.py --port "$PORT" --seconds "$SECONDS_"
kill -INT "$SERVE"
wait "$SERVE" || true
tail -n 3 "$OUT/serve.log"
"$TL" plot "$OUT/robot-0" > /dev/null
echo "video: $OUT/wander.mp4, figures: $OUT/robot-0/xy.png"
