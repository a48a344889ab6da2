#!/usr/bin/env bash
# Two halves of one GPU measurement on the lent NVIDIA machine (see BENCHMARKS.md).
#
#   bash tools/device-bench.sh pack        # here: release build, strip + gzip into .carry/
#   bash tools/device-bench.sh run         # there (the device `run` command, carry .gl .carry):
#                                          # bench (all sweeps) + overhead into $OUT/b.tgz
#                                          # (env BENCH_ARGS: bench arguments, e.g.
#                                          # "--effects fog,glow"; SKIP_OVERHEAD=1: no overhead;
#                                          # SKIP_BENCH=1: no bench; OVERHEAD_ARGS: overhead arguments,
#                                          # e.g. "--effects glow")
#
# One call measures everything (a cold machine start costs about a minute of device time, a
# failed one 1-2 minutes), and the clock log shows the card stayed at its boost clock.
set -euo pipefail
case "${1:-}" in
pack)
    [ -d .gl ] || bash ../shared/tools/device-prep.sh
    cargo build --release --example bench --example overhead
    mkdir -p .carry
    for b in bench overhead; do
        strip -o "/tmp/$b" "target/release/examples/$b"
        gzip -c "/tmp/$b" > ".carry/$b.gz"
    done
    cp /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf .carry/ 2>/dev/null || true
    ls -l .carry
    echo "commit $(git rev-parse --short HEAD) packed"
    ;;
run)
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
    export WGPU_BACKEND=vulkan
    if [ -f .carry/DejaVuSans.ttf ]; then
        mkdir -p /usr/share/fonts/truetype/dejavu
        cp .carry/DejaVuSans.ttf /usr/share/fonts/truetype/dejavu/
    fi
    for b in bench overhead; do gunzip -c ".carry/$b.gz" > "/tmp/$b"; chmod +x "/tmp/$b"; done
    mkdir -p "$OUT/b"
    nvidia-smi --query-gpu=name,driver_version --format=csv > "$OUT/b/gpu.txt" || true
    nvidia-smi --query-gpu=timestamp,clocks.sm,clocks.mem,utilization.gpu,power.draw \
        --format=csv -lms 100 > "$OUT/b/clocks.csv" 2>/dev/null &
    smi=$!
    # SKIP_OVERHEAD=1: bench only (when device time is short)
    if [ -z "${SKIP_OVERHEAD:-}" ]; then
        /tmp/overhead ${OVERHEAD_ARGS:-} > "$OUT/b/overhead.csv" 2> "$OUT/b/overhead.err"
    fi
    if [ -z "${SKIP_BENCH:-}" ]; then
        /tmp/bench ${BENCH_ARGS:-} --out "$OUT/b" 2>&1 | tail -4
    fi
    kill "$smi" 2>/dev/null || true
    (cd "$OUT" && tar czf b.tgz b && rm -rf b)
    ;;
*)
    echo "usage: bash tools/device-bench.sh pack|run" >&2
    exit 2
    ;;
esac
