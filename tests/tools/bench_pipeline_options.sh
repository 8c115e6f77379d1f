#!/usr/bin/env bash
# tools/bench-pipeline's command line: --help, bad options (exit 2, the message names the
# option), a missing build (exit 1, the message names the executable). Runs nothing heavy.
set -u
tool=$1
fails=0
check() {  # expected-exit pattern command...
  local want=$1 pattern=$2; shift 2
  local out rc
  out=$("$@" 2>&1); rc=$?
  if [[ $rc -ne $want ]] || ! grep -qF -- "$pattern" <<< "$out"; then
    echo "FAIL: $* -> exit $rc (want $want), output:"; echo "$out"; fails=$((fails + 1))
  else
    echo "ok: $* -> exit $rc"
  fi
}
check 0 "--modes LIST" "$tool" --help
check 2 "--dds 'foo': expected fastdds or cyclone" "$tool" --dds foo
check 2 "--modes: unknown mode 'bogus'" "$tool" --modes bogus
check 2 "--refs: unknown reference 'x'" "$tool" --refs x
check 2 "--scale 'big': expected a number" "$tool" --scale big
check 2 "unknown option '--frobnicate'" "$tool" --frobnicate 1
check 2 "--preset: needs a value" "$tool" --preset
check 1 "omnislam-simulate not found: build it" "$tool" --build /nonexistent-build-dir

# omnislam-bench-report on hand-made pieces: goals and the transport table parsed.
report=${2:-}
if [[ -n $report ]]; then
  d=$(mktemp -d)
  stats='{"n": 29, "p50_ms": 20.0, "p90_ms": 40.0, "p99_ms": 90.0, "max_ms": 90.0}'
  cat > "$d/trace.json" <<JSON
{"frames_published": 30, "poses_delivered": 30, "sustained_hz": 6.5, "warmup_frames": 0,
 "end_to_end": $stats, "stages": {"tracker": $stats}, "cameras": [], "publish_spread": $stats,
 "between_frames": $stats,
 "frames": [{"frame_seq": 0, "end_to_end_ns": 90000000, "tracker_ns": 80000000, "slowest_camera": 3},
            {"frame_seq": 1, "end_to_end_ns": 20000000, "tracker_ns": null, "slowest_camera": -1},
            {"frame_seq": 2, "end_to_end_ns": 40000000, "tracker_ns": 30000000, "slowest_camera": 1}]}
JSON
  cat > "$d/usage.json" <<JSON
{"services": [{"name": "tracker_0", "cpu_s": 2.5, "peak_rss_mib": 140.0}], "total": {"cpu_s": 2.5, "peak_rss_mib_sum": 140.0}}
JSON
  cat > "$d/transport.txt" <<'TXT'
omnislam transport benchmark (2 s per point, loopback, two processes)
profile      size     | rtt p50 us rtt p99 us | MB/s         | ddsperf p50/p99 us, MB/s     | ratio ours/ddsperf p50, MB/s
fastdds-udp  6.0 MB   | 8093.0     9000.0     | 222          | 2653.0/30000.0, 574          | 3.05x, 0.39x
TXT
  check 0 "MET  lockstep >= 6 Hz" "$report" --lockstep-trace "$d/trace.json" --lockstep-usage "$d/usage.json" \
    --live-trace "$d/trace.json" --live-usage "$d/usage.json" --transport-text "$d/transport.txt" --json "$d/all.json"
  check 0 "NO   lockstep >= 20 Hz" "$report" --lockstep-trace "$d/trace.json"
  check 0 "MET  live p99 <= 100 ms" "$report" --live-trace "$d/trace.json"
  check 0 "live slowest frames (frame_seq, publish->pose ms): #0 90 (tracker 80, cam 3), #2 40 (tracker 30, cam 1), #1 20 (tracker -, cam -1)" \
    "$report" --live-trace "$d/trace.json"
  check 0 "rtt p50 8093 us vs ddsperf 2653 us (3.05x), 222 vs 574 MB/s (0.39x)" "$report" --transport-text "$d/transport.txt"
  check 0 '"ratio_throughput": 0.39' cat "$d/all.json"
  check 1 "cannot read" "$report" --live-trace "$d/missing.json"
  rm -rf "$d"
fi
exit $((fails > 0))
