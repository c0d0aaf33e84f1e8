#!/usr/bin/env bash
# Runs every benchmark whose figures the README's Benchmarks section holds, on
# this machine, and prints them (a log, not a test: timings are never asserted).
#
#   ./bench.sh            everything (about 15 minutes on a 2-core machine)
#   ./bench.sh kin        only the Rust kinematics (criterion and ik_stats)
#   ./bench.sh render     only the renderer and the program
#   ./bench.sh python     only the Python script and its peers
#   ./bench.sh window     the window under Xvfb (builds rprkin-gui, release)
#   ./bench.sh live       `rprkin serve` on localhost
#
# The Python part builds the extension (release) into its own environment,
# .venv-bench, with the peers the tests do not install: matplotlib, Pinocchio
# (`pin`) and Robotics Toolbox for Python. A peer that cannot be installed
# is reported as missing, not skipped silently.
set -euo pipefail
cd "$(dirname "$0")"
what="${1:-all}"
step() { printf '\n== %s\n' "$*"; }
want() { [ "$what" = all ] || [ "$what" = "$1" ]; }

step "machine"
date -u '+%Y-%m-%d %H:%M UTC'
grep -m1 'model name' /proc/cpuinfo || true
echo "cores: $(nproc); $(grep -o -w -m1 -e avx512f -e avx2 /proc/cpuinfo | sort -u | tr '\n' ' ')"
rustc -V
git log -1 --format='commit %h %s' 2>/dev/null || true

# The clock now and at the end (crates/kin/benches/clock.rs): this machine's
# cores boost and throttle, so figures from different clocks are not the code's.
clock() { cargo bench --locked --quiet -p rprkin-kin --bench clock 2>/dev/null | grep '^clock'; }
clock
cargo build --release --locked --quiet --bin rprkin
bin="$PWD/target/release/rprkin"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
TIMEFORMAT='%R s wall'
# Mesa's Vulkan driver wants a private runtime folder (else one warning a run).
if [ ! -d "${XDG_RUNTIME_DIR:-}" ]; then
  export XDG_RUNTIME_DIR="$tmp/xdg"
  mkdir -m 700 "$XDG_RUNTIME_DIR"
fi

if want kin; then
  step "Rust kinematics (criterion: cargo bench -p rprkin-kin --bench kin)"
  # criterion prints a long name on a line of its own, its time on the next.
  cargo bench --locked -p rprkin-kin --bench kin -- --warm-up-time 1 --measurement-time 3 2>&1 \
    | awk '/^[^ ]/ && !/^(Benchmarking|Found|Warning|Running|Gnuplot|Compiling|Finished)/ {name=$0}
           / time: / {sub(/^ +/, ""); if ($1 == "time:") print name " " $0; else print $0}' \
    | sed 's/  */ /g'
  step "Rust numeric IK, iiwa (cargo bench -p rprkin-kin --bench ik_stats)"
  cargo bench --locked -p rprkin-kin --bench ik_stats 2>&1 | grep -vE '^ *(Compiling|Finished|Running)'
fi

if want render; then
  step "renderer in one process (cargo bench -p rprkin-app --bench render_fps)"
  cargo bench --locked -p rprkin-app --bench render_fps 2>&1 | grep -vE '^ *(Compiling|Finished|Running)'
  step "the program: 600 frames 640 x 480 into PNG files (three runs)"
  for _ in 1 2 3; do time "$bin" animate --frames 600 --no-gif --no-mcap --out "$tmp/a" >/dev/null; done
  step "the same, --msaa 1 (three runs)"
  for _ in 1 2 3; do time "$bin" animate --frames 600 --no-gif --no-mcap --msaa 1 --out "$tmp/a" >/dev/null; done
  step "1920 x 1080, 200 frames into PNG files (two runs; then with the GIF and MCAP)"
  for _ in 1 2; do time "$bin" animate --frames 200 --size 1920x1080 --no-gif --no-mcap --out "$tmp/b" >/dev/null; done
  time "$bin" animate --frames 200 --size 1920x1080 --out "$tmp/b" >/dev/null
  step "default run, warm (rprkin: 60 frames, GIF, MCAP, joint plot; five runs)"
  mkdir -p "$tmp/c"
  (cd "$tmp/c" && "$bin" >/dev/null)
  for _ in 1 2 3 4 5; do (cd "$tmp/c" && time "$bin" >/dev/null); done
  step "peak memory: 3000 frames 640 x 480 with GIF and MCAP, and 600 frames"
  if [ -x /usr/bin/time ]; then
    for n in 3000 600; do
      /usr/bin/time -f "$n frames: %e s wall, peak resident %M KiB" "$bin" animate --frames "$n" --out "$tmp/d" >/dev/null
    done
  else
    echo "(GNU time is missing: apt-get install time)"
  fi
  rm -rf "$tmp/a" "$tmp/b" "$tmp/c" "$tmp/d"
fi

if want python || want render || want live; then
  [ -x .venv-bench/bin/python ] || python3 -m venv .venv-bench
  py=.venv-bench/bin/python
  # The live benchmark uses the test suite's Foxglove client; the peers are
  # for the frames (matplotlib) and the Python script (Pinocchio, RTB).
  "$py" -m pip install --quiet --disable-pip-version-check numpy matplotlib -r tests/python/requirements.txt
  if want python; then
    for peer in pin roboticstoolbox-python; do
      "$py" -m pip install --quiet --disable-pip-version-check --only-binary=:all: "$peer" \
        || echo "($peer could not be installed here)"
    done
  fi
fi

if want render; then
  step "the same 600 frames against matplotlib in the same run (crates/py/bench/matplotlib_peer.py)"
  "$py" crates/py/bench/matplotlib_peer.py 600 "$bin"
fi

if want python; then
  step "Python (crates/py/bench/bench.py; the extension built with maturin, release)"
  "$py" -m pip install --quiet --disable-pip-version-check ./crates/py
  "$py" crates/py/bench/bench.py
fi

if want window; then
  step "the window: dragging a slider, then playing (rprkin-gui --bench 4 under xvfb-run, 1280 x 720; three runs)"
  if command -v xvfb-run >/dev/null; then
    cargo build --release --locked --quiet -p rprkin-gui
    for _ in 1 2 3; do
      xvfb-run -a -s "-screen 0 1400x900x24" target/release/rprkin-gui --bench 4
      echo
    done
  else
    echo "(xvfb-run is missing: ./test.sh installs it as root)"
  fi
fi

if want live; then
  step "live: rprkin serve on localhost (tests/python/bench_live.py)"
  "$py" tests/python/bench_live.py "$bin"
fi

step "machine, at the end"
date -u '+%Y-%m-%d %H:%M UTC'
clock
