#!/usr/bin/env bash
# On-target conformance and cost of the MICRO chain on emulated Cortex-M
# (tests/firmware). Needs qemu-system-arm and the thumbv7em target.
#
#   1. No panic path: examples/no_panic links only if the optimizer removed
#      every panic from blob validation, front end, inference and pose
#      (with the DSP convolution and with the portable one).
#   2. Conformance: examples/conformance on QEMU mps2-an386 (Cortex-M4F) and
#      mps2-an500 (Cortex-M7) with the core's `dsp` feature (SXTB16/SMLAD),
#      and on mps2-an505 (Cortex-M33, thumbv8m.main) twice: with its DSP
#      extension (target-cpu cortex-m33) and the dsp kernels, and with the
#      portable kernels: every layer's CRC and the pose bits must equal
#      fixtures/golden (written by `radarloc golden`).
#   3. examples/kernels: the assembly-only fast paths (the upsample's table
#      builder and row loops) against TFLite's general requantization over
#      400 parameter sets, on the M4F and the M33 with DSP.
#   4. A mutated build (one expected CRC flipped) must fail and name op 37.
#   5. The cost table: instructions per stage (-icount shift=7), flash/RAM
#      from llvm-size, stack high-water mark by painting; then the M4F's
#      per-op costs by op class next to CMSIS-NN's on the same shapes
#      (scripts/cmsis-compare.sh, docs/cmsis-nn-micro.tsv).
set -euo pipefail
cd "$(dirname "$0")/../tests/firmware"

rustup target add thumbv7em-none-eabihf thumbv8m.main-none-eabihf >/dev/null
rustup component add llvm-tools >/dev/null
tools="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/^host: //p')/bin"
elf=target/thumbv7em-none-eabihf/release/examples
elf33=target/thumbv8m.main-none-eabihf/release/examples

run_on() { # cpu machine elf
  qemu-system-arm -cpu "$1" -machine "$2" -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=7,align=off,sleep=off \
    -kernel "$3"
}

echo "== no panic path in the inference call"
cargo build --release --example no_panic --no-default-features
cargo build --release --example no_panic --no-default-features --target thumbv8m.main-none-eabihf
cargo build --release --example no_panic
echo "no_panic links for thumbv7em (portable and dsp) and thumbv8m.main: no panic is reachable"

cargo build --release --example conformance
for board in "cortex-m4 mps2-an386" "cortex-m7 mps2-an500"; do
  set -- $board
  echo "== conformance on $2 ($1)"
  run_on "$1" "$2" "$elf/conformance" | tee "target/conformance-$2.log"
  grep -q '^PASS$' "target/conformance-$2.log"
  grep -q '^cost data-independent=yes$' "target/conformance-$2.log"
  grep -q '^cost filter predict+update=[0-9]' "target/conformance-$2.log"
done
cargo build --release --example conformance --no-default-features --target thumbv8m.main-none-eabihf
echo "== conformance on mps2-an505 (cortex-m33, portable kernels)"
run_on cortex-m33 mps2-an505 "$elf33/conformance" | tee target/conformance-mps2-an505.log
grep -q '^PASS$' target/conformance-mps2-an505.log
grep -q '^cost data-independent=yes$' target/conformance-mps2-an505.log
# The M33 with its DSP extension (target-cpu cortex-m33 has it): the dsp
# kernels, as on the M4F/M7.
CARGO_TARGET_DIR=target/m33dsp CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_RUSTFLAGS="-C target-cpu=cortex-m33" \
  cargo build --release --example conformance --target thumbv8m.main-none-eabihf
echo "== conformance on mps2-an505 (cortex-m33 with DSP, dsp kernels)"
run_on cortex-m33 mps2-an505 target/m33dsp/thumbv8m.main-none-eabihf/release/examples/conformance | tee target/conformance-mps2-an505-dsp.log
grep -q '^PASS$' target/conformance-mps2-an505-dsp.log
grep -q '^cost data-independent=yes$' target/conformance-mps2-an505-dsp.log

echo "== kernels whose fast path is target-only assembly, checked on target"
cargo build --release --example kernels
run_on cortex-m4 mps2-an386 "$elf/kernels" | tee target/kernels-mps2-an386.log
grep -q '^PASS upsample2x_s8' target/kernels-mps2-an386.log
CARGO_TARGET_DIR=target/m33dsp CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_RUSTFLAGS="-C target-cpu=cortex-m33" \
  cargo build --release --example kernels --target thumbv8m.main-none-eabihf
run_on cortex-m33 mps2-an505 target/m33dsp/thumbv8m.main-none-eabihf/release/examples/kernels | tee target/kernels-mps2-an505-dsp.log
grep -q '^PASS upsample2x_s8' target/kernels-mps2-an505-dsp.log

echo "== a one-bit mismatch is caught and named"
CARGO_TARGET_DIR=target/mutate cargo build --release --example conformance --features mutate
if run_on cortex-m4 mps2-an386 target/mutate/thumbv7em-none-eabihf/release/examples/conformance >target/mutate.log; then
  echo "the mutated build passed"; exit 1
fi
grep 'first diverging layer is op 37' target/mutate.log

section() { # elf name → bytes
  "$tools/llvm-size" -A "$1" | awk -v s="$2" '$1 == s { print $2 }'
}
stage() { # log name → instructions of scan 0
  sed -n "s/^cost scan=0 .*\b$2=\([0-9]*\).*/\1/p" "$1" | head -1
}
ms() { # instructions MHz → milliseconds at one instruction per cycle
  awk -v n="$1" -v f="$2" 'BEGIN { printf "%.1f", n / (f * 1000) }'
}
m4=target/conformance-mps2-an386.log
m7=target/conformance-mps2-an500.log
m33=target/conformance-mps2-an505.log
echo
echo "## MICRO on emulated Cortex-M (one scan; identical for every fixture scan)"
echo
m33d=target/conformance-mps2-an505-dsp.log
echo "| stage | instructions (M4F, an386) | instructions (M7, an500) | instructions (M33 + DSP, an505) | instructions (M33 portable, an505) | ms at 168 MHz (M4) | ms at 480 MHz (M7) |"
echo "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"
for s in conversion attention encoder head total; do
  a=$(stage $m4 $s); b=$(stage $m7 $s); d=$(stage $m33d $s); c=$(stage $m33 $s)
  echo "| $s | $a | $b | $d | $c | $(ms "$a" 168) | $(ms "$b" 480) |"
done
total=$(stage $m4 total)
ratio() { awk -v n="$total" -v f="$1" 'BEGIN { printf "%.2f", n / (f * 1e3) / 250 }'; }
echo "| budget (4 Hz radar) | | | | | 250.0 ($(ratio 168)× the budget) | 250.0 ($(ratio 480)× the budget) |"
filt() { sed -n 's/^cost filter predict+update=\([0-9]*\)/\1/p' "$1"; }
a=$(filt $m4); b=$(filt $m7); d=$(filt $m33d); c=$(filt $m33)
echo "| pose filter (one predict + update) | $a | $b | $d | $c | $(ms "$a" 168) | $(ms "$b" 480) |"
echo
p=$elf/no_panic
c=$elf/conformance
echo "| program | flash: .text | flash: .rodata | RAM: .data | RAM: .bss | stack high-water |"
echo "| --- | ---: | ---: | ---: | ---: | ---: |"
echo "| integration (examples/no_panic: blob, LUT, buffers) | $(section $p .text) | $(section $p .rodata) | $(section $p .data) | $(section $p .bss) | – |"
echo "| conformance (+ 4 scans, vectors, semihosting) | $(section $c .text) | $(section $c .rodata) | $(section $c .data) | $(section $c .bss) | $(sed -n 's/^stack high-water=\([0-9]*\) bytes/\1/p' $m4) |"
echo
echo "## Against CMSIS-NN on the M4F (the same 90 layer shapes; docs/cmsis-nn-micro.tsv)"
echo
bash ../../scripts/cmsis-compare.sh "$PWD/$m4"
