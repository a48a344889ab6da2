#!/usr/bin/env bash
# Two halves of one GPU measurement on the lent NVIDIA machine (see BENCHMARKS.md).
#
#   bash tools/device-bench.sh pack        # here: release build, strip + gzip into .carry/
#   bash tools/device-bench.sh pack-tests OLD_TARGET
#                                          # here: the workspace's test binaries (release) and
#                                          # overhead, plus the old commit's pin test and overhead
#                                          # from OLD_TARGET (a target dir built at that commit)
#   bash tools/device-bench.sh run-tests   # there: every test binary, the old commit's pins
#                                          # checked by the new pin test, overhead old and new
#                                          # (fog, glow --quick) into $OUT/t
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
pack-tests)
    old="${2:?usage: pack-tests OLD_TARGET_DIR}"
    [ -d .gl ] || bash ../shared/tools/device-prep.sh
    rm -rf .carry && mkdir -p .carry/tests .carry/old
    cargo build --release -p sfumato-lab --example overhead
    cargo test --release --no-run --message-format=json 2>/dev/null \
        | python3 -c 'import json,sys
for l in sys.stdin:
    m=json.loads(l)
    if m.get("reason")=="compiler-artifact" and m.get("executable") and m["profile"]["test"]:
        print(m["target"]["name"], m["executable"])' > /tmp/tests.txt
    while read -r name exe; do
        strip -o "/tmp/t_$name" "$exe" && gzip -c "/tmp/t_$name" > ".carry/tests/$name.gz"
    done < /tmp/tests.txt
    mkdir -p .carry/new
    strip -o /tmp/overhead target/release/examples/overhead && gzip -c /tmp/overhead > .carry/new/overhead.gz
    strip -o /tmp/old_overhead "$old/release/examples/overhead" && gzip -c /tmp/old_overhead > .carry/old/overhead.gz
    pin=$(ls -t "$old"/release/deps/pin-* | grep -v '\.d$' | head -1)
    strip -o /tmp/old_pin "$pin" && gzip -c /tmp/old_pin > .carry/old/pin.gz
    du -sh .carry; ls -l .carry/tests .carry/old
    ;;
run-tests)
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
    export WGPU_BACKEND=vulkan
    mkdir -p "$OUT/t" /tmp/bin
    nvidia-smi --query-gpu=name,driver_version --format=csv > "$OUT/t/gpu.txt" || true
    for f in .carry/tests/*.gz .carry/old/*.gz .carry/new/*.gz; do
        n=$(basename "$f" .gz); d=/tmp/bin/$(basename "$(dirname "$f")")_$n
        gunzip -c "$f" > "$d"; chmod +x "$d"
    done
    # the old commit's default outputs pinned on this card, then compared by the new pin test
    SFUMATO_PIN=write SFUMATO_PIN_DIR=/tmp/pins /tmp/bin/old_pin > "$OUT/t/pin_write.txt" 2>&1 || true
    SFUMATO_PIN_DIR=/tmp/pins /tmp/bin/tests_pin > "$OUT/t/pin_compare.txt" 2>&1 \
        && echo "pin old->new: ok" || echo "pin old->new: FAILED"
    cp /tmp/pins/*.txt "$OUT/t/" 2>/dev/null || true
    for b in /tmp/bin/tests_*; do
        n=${b#/tmp/bin/tests_}
        timeout 240 "$b" > "$OUT/t/test_$n.txt" 2>&1 && echo "test $n: ok" || echo "test $n: FAILED"
    done
    for who in old new; do
        bin=/tmp/bin/${who}_overhead
        "$bin" --effects fog > "$OUT/t/overhead_fog_$who.csv" 2> "$OUT/t/overhead_fog_$who.err" || true
        "$bin" --effects glow --quick > "$OUT/t/overhead_glow_$who.csv" 2> "$OUT/t/overhead_glow_$who.err" || true
    done
    ;;
*)
    echo "usage: bash tools/device-bench.sh pack|run|pack-tests OLD|run-tests" >&2
    exit 2
    ;;
esac
