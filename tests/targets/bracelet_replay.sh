#!/usr/bin/env bash
# The real `bracelet` program with --replay on bundled traces: its loop, signal handling and output
# exercised without hardware (CTest cases of firmware/linux/CMakeLists.txt).
#   bracelet_replay.sh CASE BRACELET SOURCE_DIR WORK_DIR [HOST_SIM]
# CASE: imu-golden, imu-max-ticks, imu-sigint, imu-polled-bridge, arm-host-sim, arm-max-ticks,
# arm-sigint, replay-errors. Prints what it checked; exits 1 at the first check that fails.
set -uo pipefail
case_name=$1 bracelet=$2 src=$3 work=$4 host_sim=${5:-}
conf=$src/tests/targets/data
golden=$src/tests/data/imu_node_synthetic_4s.golden.csv
spi_trace=$src/tests/data/imu_node_synthetic_4s_spi.trace
i2c_trace=$src/tests/data/imu_node_synthetic_4s_i2c.trace
arm_trace=$src/host-sim/data/motion1/node.trace.xz
mkdir -p "$work"
out=$work/$case_name.out
err=$work/$case_name.err

fail() {
  echo "FAIL: $*"
  echo "--- stderr:"
  cat "$err" 2>/dev/null
  exit 1
}
expect_rc() {  # expect_rc WANT GOT WHAT
  [[ $2 -eq $1 ]] || fail "$3: exit code $2, expected $1"
}
# The output is a prefix of FILE (whole lines), and shorter than it by at least one line.
expect_strict_prefix() {
  local n
  n=$(wc -l <"$out")
  [[ $n -ge 2 ]] || fail "only $n lines of output"
  [[ $n -lt $(wc -l <"$1") ]] || fail "$n lines: not stopped before the end"
  head -n "$n" "$1" | cmp -s - "$out" || fail "the $n lines are not the first $n of $1"
  echo "ok: $n lines, the first $n of $(basename "$1")"
}
# Runs bracelet with --replay-speed 1 in the background, sends SIGINT once output appeared.
run_and_interrupt() {
  # Gone first: the redirection below truncates only once the child runs, and a previous run's
  # output must not look like this one's.
  rm -f "$out" "$err"
  "$bracelet" "$@" --replay-speed 1 >"$out" 2>"$err" &
  local pid=$!
  for _ in $(seq 1 200); do  # up to 10 s for the first buffered block of output
    [[ -s $out ]] && break
    sleep 0.05
  done
  [[ -s $out ]] || { kill -KILL "$pid"; fail "no output within 10 s"; }
  kill -INT "$pid"
  wait "$pid"
  expect_rc 0 $? "after SIGINT"
  grep -q "stopped by signal" "$err" || fail "stderr does not say 'stopped by signal'"
  echo "ok: SIGINT ended the loop, exit 0"
}

case $case_name in
  imu-golden)
    for t in spi i2c; do
      trace=$spi_trace
      [[ $t == i2c ]] && trace=$i2c_trace
      "$bracelet" --config "$conf/replay_imu_$t.conf" --replay "$trace" >"$out" 2>"$err"
      expect_rc 0 $? "$t"
      cmp -s "$out" "$golden" || fail "$t: output differs from $(basename "$golden")"
      grep -q "replayed 852 of 852 records\|replayed 1226 of 1226 records" "$err" ||
        fail "$t: not every record replayed"
      echo "ok: $t trace gives $(basename "$golden") (host-sim replay's output), exit 0"
    done
    ;;
  imu-max-ticks)
    "$bracelet" --config "$conf/replay_imu_spi.conf" --replay "$spi_trace" --max-ticks 50 \
      >"$out" 2>"$err"
    expect_rc 0 $? "--max-ticks 50"
    [[ $(wc -l <"$out") -eq 51 ]] || fail "$(wc -l <"$out") lines, expected a header and 50 rows"
    expect_strict_prefix "$golden"
    ;;
  imu-sigint)
    run_and_interrupt --config "$conf/replay_imu_spi.conf" --replay "$spi_trace"
    awk -F, 'NF != 5 { bad = 1 } END { exit bad }' "$out" || fail "a line without 5 fields"
    expect_strict_prefix "$golden"
    ;;
  imu-polled-bridge)
    # A USB bridge's configuration (bus.backend = cp2130, data-ready polled) on a polled trace of
    # the golden file's motion (tests/data/imu_node_traces.md, recorded with --poll-us 1000).
    [[ -x $host_sim ]] || fail "no host-sim at '$host_sim'"
    "$host_sim" synth-orient --out "$work/synth" --seconds 6 --rate 100 --seed 3 >/dev/null 2>>"$err" &&
      "$host_sim" record-broad "$work/synth/synthetic_rotation.mat" --seconds 4 --bus spi \
        --poll-us 1000 --out "$work/polled.trace" >/dev/null 2>>"$err" ||
      fail "host-sim could not make the polled trace"
    "$bracelet" --config "$conf/replay_imu_cp2130_poll.conf" --replay "$work/polled.trace" \
      >"$out" 2>"$err"
    expect_rc 0 $? "polled cp2130 replay"
    cmp -s "$out" "$golden" || fail "output differs from $(basename "$golden")"
    grep -q "replayed \([0-9]*\) of \1 records" "$err" || fail "not every record replayed"
    echo "ok: the polled trace on a cp2130 configuration gives $(basename "$golden"), exit 0"
    ;;
  arm-host-sim)
    [[ -x $host_sim ]] || fail "no host-sim at '$host_sim'"
    "$bracelet" --config "$conf/replay_arm_motion1.conf" --replay "$arm_trace" >"$out" 2>"$err"
    expect_rc 0 $? "arm replay"
    [[ $(wc -l <"$out") -eq 6302 ]] || fail "$(wc -l <"$out") lines, expected 6301 ticks + header"
    rm -rf "$work/bundle" "$work/bundle-out"
    mkdir -p "$work/bundle"
    ln -s "$src/host-sim/data/motion1" "$work/bundle/motion1"
    "$host_sim" run-bundle "$work/bundle" --out "$work/bundle-out" --methods imu_uwb_corrected \
      --no-plots >/dev/null 2>>"$err" || fail "host-sim run-bundle failed"
    # The unit positions (ua_x_m..ua_z_m, fa_x_m..fa_z_m) against host-sim's estimate, as text.
    paste -d, <(cut -d, -f8-10,19-21 "$out" | tail -n +2) \
      <(cut -d, -f2-7 "$work/bundle-out/motion1/imu_uwb_corrected.csv" | tail -n +2) |
      awk -F, '$1 != $7 || $2 != $8 || $3 != $9 || $4 != $10 || $5 != $11 || $6 != $12 {
                 print "row " NR ": " $0; bad = 1; exit } END { exit bad }' ||
      fail "positions differ from host-sim run-bundle's"
    echo "ok: 6301 ticks, every unit position equal to host-sim run-bundle's"
    ;;
  arm-max-ticks)
    "$bracelet" --config "$conf/replay_arm_motion1.conf" --replay "$arm_trace" >"$work/$case_name.full" 2>/dev/null
    "$bracelet" --config "$conf/replay_arm_motion1.conf" --replay "$arm_trace" --max-ticks 300 \
      >"$out" 2>"$err"
    expect_rc 0 $? "--max-ticks 300"
    [[ $(wc -l <"$out") -eq 301 ]] || fail "$(wc -l <"$out") lines, expected 300 + header"
    expect_strict_prefix "$work/$case_name.full"
    ;;
  arm-sigint)
    "$bracelet" --config "$conf/replay_arm_motion1.conf" --replay "$arm_trace" >"$work/$case_name.full" 2>/dev/null
    run_and_interrupt --config "$conf/replay_arm_motion1.conf" --replay "$arm_trace"
    awk -F, 'NF != 25 { bad = 1 } END { exit bad }' "$out" || fail "a line without 25 fields"
    expect_strict_prefix "$work/$case_name.full"
    ;;
  replay-errors)
    # The wrong bus: the replay diverges at the first call, named with the trace line.
    "$bracelet" --config "$conf/replay_imu_spi.conf" --replay "$i2c_trace" >"$out" 2>"$err"
    expect_rc 1 $? "spi configuration on an i2c trace"
    grep -q "imu_node_synthetic_4s_i2c.trace:7: replay diverged at transaction #0" "$err" ||
      fail "the divergence is not named"
    # A data-ready edge time set back to 1: refused on reading, with the line.
    sed '156s/ 670000 ok$/ 1 ok/' "$spi_trace" >"$work/edge_back.trace"
    "$bracelet" --config "$conf/replay_imu_spi.conf" --replay "$work/edge_back.trace" \
      >"$out" 2>"$err"
    expect_rc 1 $? "an edge time going back"
    grep -q "edge_back.trace:156: gpio-wait edge time 1 on line 0 is before" "$err" ||
      fail "the time going back is not named"
    # A trace cut short: it ends without its end line.
    head -n 300 "$spi_trace" >"$work/cut.trace"
    "$bracelet" --config "$conf/replay_imu_spi.conf" --replay "$work/cut.trace" >"$out" 2>"$err"
    expect_rc 1 $? "a truncated trace"
    grep -q "cut.trace:301: truncated: no end line" "$err" || fail "the truncation is not named"
    "$bracelet" --config "$conf/replay_imu_spi.conf" --replay "$spi_trace" --record x.trace \
      >"$out" 2>"$err"
    expect_rc 2 $? "--record with --replay"
    echo "ok: divergence, time going back, truncation (exit 1), --record with --replay (exit 2)"
    ;;
  *)
    echo "unknown case '$case_name'"
    exit 2
    ;;
esac
