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
#      portable kernels, and on mps3-an547 (Cortex-M55, target-cpu
#      cortex-m55): every layer's CRC and the pose bits must equal
#      fixtures/golden (written by `radarloc golden`).
#   3. examples/kernels: the assembly-only fast paths (the upsample's table
#      builder and row loops, the affine's loop) against TFLite's general
#      requantization over 400 parameter sets each, on the M4F, the M33
#      with DSP and the M55 with Helium.
#   4. examples/isr_ingest: rows from SysTick at the radar's rate while the
#      main loop runs the network (every row taken, poses bit-identical);
#      examples/stm32f405 on QEMU netduinoplus2 (the part's memory map,
#      bit-identical); the real maps of the F405, H743 and S32K344 built and
#      sized; the C firmware (libradarloc_capi.a + arm-none-eabi-gcc +
#      newlib) with the same interrupt/task split, bit-identical.
#   5. A mutated build (one expected CRC flipped) must fail and name op 37.
#      examples/verify: a signed blob's verification on the M4F (SHA-256,
#      Ed25519, the whole Model::micro_verified) and the flash it adds.
#   6. The cost table: instructions per stage (-icount shift=7), flash/RAM
#      from llvm-size, stack high-water mark by painting; then the M4F's
#      per-op costs by op class next to CMSIS-NN's on the same shapes
#      (scripts/cmsis-compare.sh, docs/cmsis-nn-micro.tsv).
set -euo pipefail
cd "$(dirname "$0")/../tests/firmware"
source ../../scripts/lib/firmware-build.sh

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
fw_build --release --example no_panic --no-default-features
fw_build --release --example no_panic --no-default-features --target thumbv8m.main-none-eabihf
fw_build --release --example no_panic
echo "no_panic links for thumbv7em (portable and dsp) and thumbv8m.main: no panic is reachable"

fw_build --release --example conformance
for board in "cortex-m4 mps2-an386" "cortex-m7 mps2-an500"; do
  set -- $board
  echo "== conformance on $2 ($1)"
  run_on "$1" "$2" "$elf/conformance" | tee "target/conformance-$2.log"
  grep -q '^PASS$' "target/conformance-$2.log"
  grep -q '^cost data-independent=yes$' "target/conformance-$2.log"
  grep -q '^cost filter predict+update=[0-9]' "target/conformance-$2.log"
done
fw_build --release --example conformance --no-default-features --target thumbv8m.main-none-eabihf
echo "== conformance on mps2-an505 (cortex-m33, portable kernels)"
run_on cortex-m33 mps2-an505 "$elf33/conformance" | tee target/conformance-mps2-an505.log
grep -q '^PASS$' target/conformance-mps2-an505.log
grep -q '^cost data-independent=yes$' target/conformance-mps2-an505.log
# The M33 with its DSP extension (target-cpu cortex-m33 has it): the dsp
# kernels, as on the M4F/M7.
CARGO_TARGET_DIR=target/m33dsp CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_RUSTFLAGS="-C target-cpu=cortex-m33" \
  fw_build --release --example conformance --target thumbv8m.main-none-eabihf
echo "== conformance on mps2-an505 (cortex-m33 with DSP, dsp kernels)"
run_on cortex-m33 mps2-an505 target/m33dsp/thumbv8m.main-none-eabihf/release/examples/conformance | tee target/conformance-mps2-an505-dsp.log
grep -q '^PASS$' target/conformance-mps2-an505-dsp.log
grep -q '^cost data-independent=yes$' target/conformance-mps2-an505-dsp.log

# The Cortex-M55 (mps3-an547, Armv8.1-M with Helium): thumbv8m.main with
# target-cpu cortex-m55 (its DSP extension: the dsp kernels), the board's
# own memory map and counter (--features board-an547).
CARGO_TARGET_DIR=target/m55 CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_RUSTFLAGS="-C target-cpu=cortex-m55" \
  fw_build --release --example conformance --target thumbv8m.main-none-eabihf --features board-an547
echo "== conformance on mps3-an547 (cortex-m55, dsp kernels)"
run_on cortex-m55 mps3-an547 target/m55/thumbv8m.main-none-eabihf/release/examples/conformance | tee target/conformance-mps3-an547.log
grep -q '^PASS$' target/conformance-mps3-an547.log
grep -q '^cost data-independent=yes$' target/conformance-mps3-an547.log
# And with the core's Helium convolutions (--features mve): conformance,
# and no_panic, which links only if no panic is reachable there either.
CARGO_TARGET_DIR=target/m55mve CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_RUSTFLAGS="-C target-cpu=cortex-m55" \
  fw_build --release --example conformance --example no_panic --target thumbv8m.main-none-eabihf \
  --features board-an547,mve
echo "== conformance on mps3-an547 (cortex-m55, Helium kernels)"
run_on cortex-m55 mps3-an547 target/m55mve/thumbv8m.main-none-eabihf/release/examples/conformance | tee target/conformance-mps3-an547-mve.log
grep -q '^PASS$' target/conformance-mps3-an547-mve.log
grep -q '^cost data-independent=yes$' target/conformance-mps3-an547-mve.log

echo "== kernels whose fast path is target-only assembly, checked on target"
fw_build --release --example kernels
run_on cortex-m4 mps2-an386 "$elf/kernels" | tee target/kernels-mps2-an386.log
grep -q '^PASS upsample2x_s8' target/kernels-mps2-an386.log
grep -q '^PASS affine_s8' target/kernels-mps2-an386.log
CARGO_TARGET_DIR=target/m33dsp CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_RUSTFLAGS="-C target-cpu=cortex-m33" \
  fw_build --release --example kernels --target thumbv8m.main-none-eabihf
run_on cortex-m33 mps2-an505 target/m33dsp/thumbv8m.main-none-eabihf/release/examples/kernels | tee target/kernels-mps2-an505-dsp.log
grep -q '^PASS upsample2x_s8' target/kernels-mps2-an505-dsp.log
grep -q '^PASS affine_s8' target/kernels-mps2-an505-dsp.log
# The M55 with Helium: the affine's `mve` loop against the same form.
CARGO_TARGET_DIR=target/m55mve CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_RUSTFLAGS="-C target-cpu=cortex-m55" \
  fw_build --release --example kernels --target thumbv8m.main-none-eabihf --features board-an547,mve
run_on cortex-m55 mps3-an547 target/m55mve/thumbv8m.main-none-eabihf/release/examples/kernels | tee target/kernels-mps3-an547-mve.log
grep -q '^PASS upsample2x_s8' target/kernels-mps3-an547-mve.log
grep -q '^PASS affine_s8' target/kernels-mps3-an547-mve.log

echo "== rows from an interrupt at the radar's rate while the network runs (mps2-an386)"
fw_build --release --example isr_ingest
run_on cortex-m4 mps2-an386 "$elf/isr_ingest" | tee target/isr-mps2-an386.log
grep -q '^PASS$' target/isr-mps2-an386.log

echo "== STM32F405 (QEMU netduinoplus2; the CCM QEMU lacks moved into its extra SRAM)"
CARGO_TARGET_DIR=target/stm32f405-qemu fw_build --release --features qemu-netduinoplus2 --example stm32f405
(cd ../.. && qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial stdio \
  -semihosting-config enable=on,target=native -icount shift=7,align=off,sleep=off \
  -kernel tests/firmware/target/stm32f405-qemu/thumbv7em-none-eabihf/release/examples/stm32f405) |
  tee target/stm32f405.log
grep -q '^PASS$' target/stm32f405.log
# The real parts' memory maps, built and sized: the F405/407 (with CCM),
# the H743 and the S32K344 (Cortex-M7).
CARGO_TARGET_DIR=target/stm32f405 fw_build --release --features board-stm32f405 --example stm32f405 --example no_panic
for b in stm32h743 s32k344; do
  CARGO_TARGET_DIR=target/$b fw_build --release --features board-$b --example no_panic
done

echo "== C firmware: libradarloc_capi.a linked by arm-none-eabi-gcc (newlib) on mps2-an386"
if ! command -v arm-none-eabi-gcc >/dev/null; then
  apt-get update -qq && apt-get install -y --no-install-recommends gcc-arm-none-eabi libnewlib-arm-none-eabi
fi
c_elf=$(bash ../../radarloc-capi/firmware/build.sh)
(cd ../.. && run_on cortex-m4 mps2-an386 "$c_elf") | tee target/c-firmware.log
grep -q '^PASS$' target/c-firmware.log

echo "== signed blobs: the cost of verification on mps2-an386"
# A test key from a fixed seed (it secures nothing; Ed25519 verification
# time depends on key and signature, so a reproducible count needs one).
signed=$PWD/target/fw-signed
rm -rf "$signed" && mkdir -p "$signed"
(cd ../.. && cargo build --release -p radarloc-host --bin radarloc -q)
../../target/release/radarloc keygen --out "$signed/test" \
  --test-seed 5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a >/dev/null
../../target/release/radarloc sign --key "$signed/test.key.pem" --version 1 ../../fixtures/models/micro.rlm \
  --out "$signed/micro-signed.rlm" >/dev/null
# examples/verify times it; no_panic with `signed` verifies at boot and is
# sized against the plain one. It is built with find-panics: one bounds
# check in the Ed25519 arithmetic stays (curve25519-dalek's NAF table
# lookup, whose index is below 8 by the NAF's width but not as far as the
# optimizer can tell), so the build lists every panic call and fails on
# any other. Built in the default target folder (only this crate is
# rebuilt), the ELFs kept in target/signed-elf, and the plain no_panic
# rebuilt for the size table.
RADARLOC_FW_SIGNED_BLOB="$signed/micro-signed.rlm" RADARLOC_FW_PUBKEY="$signed/test.pub.bin" \
  fw_build --release --example verify --example no_panic --features signed,find-panics
mkdir -p target/signed-elf && cp "$elf/verify" "$elf/no_panic" target/signed-elf/
bash ../../scripts/find-panics.sh target/signed-elf/no_panic > target/signed-panics.txt
awk '/^== call/ { if (n++ && blk !~ /NafLookupTable5/) bad++; blk = ""; next } { blk = blk $0 }
     END { if (n && blk !~ /NafLookupTable5/) bad++
           printf "signed boot: %d panic call(s), %d outside the audited NAF lookup\n", n, bad; exit bad > 0 }' \
  target/signed-panics.txt || { cat target/signed-panics.txt; exit 1; }
fw_build --release --example no_panic
run_on cortex-m4 mps2-an386 target/signed-elf/verify | tee target/verify-mps2-an386.log
grep -q '^PASS$' target/verify-mps2-an386.log
# The signed blob required at boot, then the golden scans through it: every
# layer bit-identical to the host (vectors made for the signed blob).
fx=../../fixtures/sim
../../target/release/radarloc golden --model "$signed/micro-signed.rlm" --out "$signed/golden" --scans \
  $fx/2019-01-10-13-30-44/radar/1547127044000000.png $fx/2019-01-10-13-30-44/radar/1547127044252500.png \
  $fx/2019-01-11-13-46-45/radar/1547214405000000.png $fx/2019-01-11-13-46-45/radar/1547214405252500.png >/dev/null
RADARLOC_FW_BLOB="$signed/micro-signed.rlm" RADARLOC_FW_GOLDEN="$signed/golden" RADARLOC_FW_PUBKEY="$signed/test.pub.bin" \
  fw_build --release --example conformance --features signed
run_on cortex-m4 mps2-an386 "$elf/conformance" | tee target/conformance-signed.log
grep -q '^signature verified' target/conformance-signed.log
grep -q '^PASS$' target/conformance-signed.log
fw_build --release --example conformance

echo "== a one-bit mismatch is caught and named"
CARGO_TARGET_DIR=target/mutate fw_build --release --example conformance --features mutate
if run_on cortex-m4 mps2-an386 target/mutate/thumbv7em-none-eabihf/release/examples/conformance >target/mutate.log; then
  echo "the mutated build passed"; exit 1
fi
grep 'first diverging layer is op 37' target/mutate.log

# The cost tables, from the logs and ELFs above, printed and written into
# docs/results/on-target.md.
bash ../../scripts/firmware-report.sh
# The cycle estimate beside the counts (the same M4F program, under a plugin).
bash ../../scripts/cycles.sh
