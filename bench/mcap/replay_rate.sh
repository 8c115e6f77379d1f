#!/usr/bin/env bash
# Lockstep replay rate: omnislam-sensor-replayer -> omnislam-record --ack over
# DDS loopback, 5 cameras, FRAMES frames. Images are the real nuScenes camera
# JPEGs of ../shared/data/nuscenes_frame (1600x900), linked in place (never
# copied). Prints frames/s and MB/s for --image-encoding png (bytes pass
# through) and raw (decoded to rgb8, 4.3 MB per image).
#   bash bench/mcap/replay_rate.sh [BUILD_DIR=build] [FRAMES=40] [DOMAIN=70] [REPLAYER_DDS=fastdds] [RECORDER_DDS=cyclone]
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${1:-build}; FRAMES=${2:-40}; DOMAIN=${3:-70}; REP_DDS=${4:-fastdds}; REC_DDS=${5:-cyclone}
SHARED=$(cd ../shared/data/nuscenes_frame && pwd)
WORK=$(mktemp -d /tmp/omnislam_replay_rate.XXXX)
trap 'rm -rf "$WORK"' EXIT
mapfile -t JPGS < <(ls "$SHARED"/*CAM_*.jpg | head -5)
{
  echo "omnislam_rig_version: 1"; echo "cameras:"
  for i in 0 1 2 3 4; do
    echo "  - name: cam$i"; echo "    model: pinhole-radtan"
    echo "    params: [1266, 1266, 800, 450, 0, 0, 0, 0, 0]"; echo "    resolution: [1600, 900]"
    echo "    T_rig_cam: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"
  done
} > "$WORK/rig.yaml"
for i in 0 1 2 3 4; do
  mkdir -p "$WORK/mav0/cam$i/data"; echo "#timestamp [ns],filename" > "$WORK/mav0/cam$i/data.csv"
  for ((k = 0; k < FRAMES; k++)); do
    t=$((1700000000000000000 + k * 100000000))
    ln -s "${JPGS[$i]}" "$WORK/mav0/cam$i/data/$t.jpg"; echo "$t,$t.jpg" >> "$WORK/mav0/cam$i/data.csv"
  done
done
BYTES=$(du -L -cb "${JPGS[@]}" | tail -1 | cut -f1)
for enc in png raw; do
  "$BUILD/tools/record/omnislam-record" "$WORK/out.mcap" --ack --qos stream --cameras 5 --compression none \
    --config "deploy/transport-loopback-$REC_DDS.yaml" --domain "$DOMAIN" > "$WORK/rec.log" 2>&1 &
  rec=$!
  start=$(date +%s.%N)
  "$BUILD/services/sensor_replayer/omnislam-sensor-replayer" "$WORK" --lockstep --image-encoding "$enc" \
    --progress 0 --config "deploy/transport-loopback-$REP_DDS.yaml" --domain "$DOMAIN" > "$WORK/rep.log" 2>&1
  end=$(date +%s.%N)
  kill -INT $rec; wait $rec || true
  # Start-up (discovery, calibration acknowledgement) is reported apart.
  first=$(grep -m1 "replaying" "$WORK/rep.log" | sed 's/^\[\([0-9:.]*\)\].*/\1/')
  done_=$(grep -m1 "done:" "$WORK/rep.log" | sed 's/^\[\([0-9:.]*\)\].*/\1/')
  secs=$(python3 -c "import sys;f=lambda s:sum(float(x)*m for x,m in zip(s.split(':'),(3600,60,1)));print(f('$done_')-f('$first'))")
  per_frame=$([ $enc = png ] && echo "$BYTES" || echo $((5 * 1600 * 900 * 3)))
  python3 -c "print(f'$enc ($REP_DDS -> $REC_DDS): $FRAMES frames x 5 cameras in {$secs:.2f} s (after start-up): {$FRAMES/$secs:.1f} frames/s, {$FRAMES*$per_frame/1e6/$secs:.0f} MB/s of images; whole run {$end-$start:.1f} s')"
  grep -h "done:" "$WORK/rep.log" | sed 's/^/  replayer /'
  grep -h "recorded" "$WORK/rec.log" | sed 's/^/  recorder /'
  rm -f "$WORK/out.mcap"
done
