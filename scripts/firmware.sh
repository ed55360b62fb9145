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
#   4. examples/isr_ingest: rows from SysTick at the radar's rate while the
#      main loop runs the network (every row taken, poses bit-identical);
#      examples/stm32f405 on QEMU netduinoplus2 (the part's memory map,
#      bit-identical); the real maps of the F405, H743 and S32K344 built and
#      sized; the C firmware (libradarloc_capi.a + arm-none-eabi-gcc +
#      newlib) with the same interrupt/task split, bit-identical.
#   5. A mutated build (one expected CRC flipped) must fail and name op 37.
#   6. The cost table: instructions per stage (-icount shift=7), flash/RAM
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

echo "== rows from an interrupt at the radar's rate while the network runs (mps2-an386)"
cargo build --release --example isr_ingest
run_on cortex-m4 mps2-an386 "$elf/isr_ingest" | tee target/isr-mps2-an386.log
grep -q '^PASS$' target/isr-mps2-an386.log

echo "== STM32F405 (QEMU netduinoplus2; the CCM QEMU lacks moved into its extra SRAM)"
CARGO_TARGET_DIR=target/stm32f405-qemu cargo build --release --features qemu-netduinoplus2 --example stm32f405
(cd ../.. && qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial stdio \
  -semihosting-config enable=on,target=native -icount shift=7,align=off,sleep=off \
  -kernel tests/firmware/target/stm32f405-qemu/thumbv7em-none-eabihf/release/examples/stm32f405) |
  tee target/stm32f405.log
grep -q '^PASS$' target/stm32f405.log
# The real parts' memory maps, built and sized: the F405/407 (with CCM),
# the H743 and the S32K344 (Cortex-M7).
CARGO_TARGET_DIR=target/stm32f405 cargo build --release --features board-stm32f405 --example stm32f405 --example no_panic
for b in stm32h743 s32k344; do
  CARGO_TARGET_DIR=target/$b cargo build --release --features board-$b --example no_panic
done

echo "== C firmware: libradarloc_capi.a linked by arm-none-eabi-gcc (newlib) on mps2-an386"
if ! command -v arm-none-eabi-gcc >/dev/null; then
  apt-get update -qq && apt-get install -y --no-install-recommends gcc-arm-none-eabi libnewlib-arm-none-eabi
fi
c_elf=$(bash ../../radarloc-capi/firmware/build.sh)
(cd ../.. && run_on cortex-m4 mps2-an386 "$c_elf") | tee target/c-firmware.log
grep -q '^PASS$' target/c-firmware.log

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
echo "## The row path on the M4F (instructions a push; a row every 105 000 at 1 600 rows/s and 168 MHz)"
echo
row() { sed -n "s/^cost row .*\b$1=\([0-9]*\).*/\1/p" "$m4"; }
isr() { sed -n "s/^isr .*\b$1=\([0-9]*\).*/\1/p" target/isr-mps2-an386.log; }
echo "| push | instructions | share of one core at 1 600 rows/s, 168 MHz |"
echo "| --- | ---: | ---: |"
share() { awk -v n="$1" 'BEGIN { printf "%.1f %%", 100 * n / 105000 }'; }
echo "| clean row, mean (conformance build) | $(row mean) | $(share "$(row mean)") |"
echo "| clean row, worst (the turn's last row) | $(row max) | $(share "$(row max)") |"
echo "| row after $(sed -n 's/^pub const MAX_FILL: u16 = \([0-9]*\);/\1/p' ../../radarloc-core/src/polar/placement.rs) lost rows, costliest window | $(row gap-burst) | $(share "$(row gap-burst)") |"
echo "| first row of a turn after the last turn's tail was lost (tail + publish + clear + head) | $(row wrap-burst) | $(share "$(row wrap-burst)") |"
echo "| in the interrupt handler (isr_ingest), mean | $(isr push-mean) | $(share "$(isr push-mean)") |"
echo "| in the interrupt handler (isr_ingest), worst | $(isr push-worst) | $(share "$(isr push-worst)") |"
echo "| take (one image copy, interrupts masked) | $(isr take-worst) | – |"
echo
grep '^isr rows' target/isr-mps2-an386.log
grep '^c-firmware rows' target/c-firmware.log
echo
echo "## Parts: flash and RAM of the MICRO integration (examples/no_panic; F405 also examples/stm32f405)"
echo
fit() { # elf region-size-bytes → used (free) for .data+.bss
  local used; used=$(( $(section "$1" .data) + $(section "$1" .bss) ))
  echo "$used B ($(( $2 - used )) B free of $2)"
}
flash() { echo "$(( $(section "$1" .text) + $(section "$1" .rodata) + $(section "$1" .vector_table) )) B of $2"; }
f405=target/stm32f405/thumbv7em-none-eabihf/release/examples
echo "| part | build | flash | SRAM (.data + .bss) | CCM (.ccmram + stack) |"
echo "| --- | --- | ---: | ---: | ---: |"
echo "| STM32F405/407 | examples/stm32f405 (arena split: 72 KiB in SRAM, 32 KiB in CCM with rows, images, stack) | $(flash $f405/stm32f405 1048576) | $(fit $f405/stm32f405 131072) | $(section $f405/stm32f405 .ccmram) B + $(sed -n 's/^stack high-water=\([0-9]*\) bytes/\1/p' target/stm32f405.log) B of 65536 |"
echo "| STM32F405/407 | examples/no_panic (all in SRAM, stack in CCM) | $(flash $f405/no_panic 1048576) | $(fit $f405/no_panic 131072) | – |"
for b in "stm32h743 STM32H743 2097152 524288" "s32k344 S32K344 4194304 524288"; do
  set -- $b
  e=target/$1/thumbv7em-none-eabihf/release/examples/no_panic
  echo "| $2 | examples/no_panic | $(flash $e $3) | $(fit $e $4) | – |"
done
echo
echo "## Against CMSIS-NN on the M4F (the same 90 layer shapes; docs/cmsis-nn-micro.tsv)"
echo
bash ../../scripts/cmsis-compare.sh "$PWD/$m4"
