#!/usr/bin/env bash
# The on-target tables of docs/results/on-target.md, from the logs and
# ELFs a run of scripts/firmware.sh left in tests/firmware/target (it
# calls this at its end): instructions per stage on every board, flash and
# RAM, the row path, the parts' memory maps, and the per-op comparison
# with CMSIS-NN (scripts/cmsis-compare.sh). Each table is printed and
# written into its block of the page (scripts/page.py).
#
#   bash scripts/firmware-report.sh
set -euo pipefail
cd "$(dirname "$0")/../tests/firmware"
tools="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/^host: //p')/bin"
elf=target/thumbv7em-none-eabihf/release/examples
section() { # elf name → bytes
  "$tools/llvm-size" -A "$1" | awk -v s="$2" '$1 == s { print $2 }'
}
stage() { # log name → instructions of scan 0
  sed -n "s/^cost scan=0 .*\b$2=\([0-9]*\).*/\1/p" "$1" | head -1
}
ms() { # instructions MHz → milliseconds at one instruction per cycle
  awk -v n="$1" -v f="$2" 'BEGIN { printf "%.1f", n / (f * 1000) }'
}
# Every table below is printed and written into its block of
# docs/results/on-target.md (scripts/page.py), so the page is what this run
# measured.
page=../../docs/results/on-target.md
block() { # name: stdin → stdout and the page's block
  local f; f=$(mktemp); cat > "$f"; echo; cat "$f"
  python3 ../../scripts/page.py "$page" "$1" < "$f"; rm -f "$f"
}
m4=target/conformance-mps2-an386.log
m7=target/conformance-mps2-an500.log
m33=target/conformance-mps2-an505.log
m33d=target/conformance-mps2-an505-dsp.log
m55=target/conformance-mps3-an547.log
m55v=target/conformance-mps3-an547-mve.log
total=$(stage $m4 total)
{
  echo "| stage, one scan | instructions (M4F, an386, dsp) | instructions (M7, an500, dsp) | instructions (M33 + DSP, an505, dsp) | instructions (M33, an505, portable) | instructions (M55, an547, dsp) | instructions (M55, an547, Helium) | ms at 168 MHz (M4, a cycle an instruction) | ms at 480 MHz (M7, the same) |"
  echo "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
  for s in "conversion|conversion (400 rows placed by angle and pushed, u8 → int8 input)" \
           "attention|attention (UNet++, 3 levels)" "encoder|encoder (DenseNet [4, 8, 8])" \
           "head|head (FC 128, two MLPs, pose with its local part)" "total|**total**"; do
    key=${s%%|*}; label=${s#*|}
    a=$(stage $m4 "$key"); b=$(stage $m7 "$key"); d=$(stage $m33d "$key"); c=$(stage $m33 "$key")
    e=$(stage $m55 "$key"); f=$(stage $m55v "$key")
    echo "| $label | $a | $b | $d | $c | $e | $f | $(ms "$a" 168) | $(ms "$b" 480) |"
  done
  ratio() { awk -v n="$total" -v f="$1" 'BEGIN { printf "%.2f", n / (f * 1e3) / 250 }'; }
  echo "| budget of a 4 Hz radar | | | | | | | 250 ($(ratio 168)× the budget) | 250 ($(ratio 480)× the budget) |"
  filt() { sed -n 's/^cost filter predict+update=\([0-9]*\)/\1/p' "$1"; }
  us() { awk -v n="$1" -v f="$2" 'BEGIN { printf "%.0f µs", n / f }'; }
  a=$(filt $m4); b=$(filt $m7); d=$(filt $m33d); c=$(filt $m33); e=$(filt $m55); f=$(filt $m55v)
  echo "| pose filter, one predict + update (tracking) | $a | $b | $d | $c | $e | $f | $(us "$a" 168) | $(us "$b" 480) |"
  echo
  echo "MICRO is $(awk -v n="$total" 'BEGIN { printf "%.2f", n / 21.42e6 }') instructions per MAC on the M4F over the whole chain (21.42 M MACs, \`radarloc inspect --preset MICRO --summary\`)."
} | block cost
p=$elf/no_panic
c=$elf/conformance
{
  echo "| program | flash .text | flash .rodata | RAM .data | RAM .bss | stack high-water |"
  echo "| --- | ---: | ---: | ---: | ---: | ---: |"
  echo "| integration (\`examples/no_panic\`: blob, LUT, buffers) | $(section $p .text) B | $(section $p .rodata) B | $(section $p .data) | $(section $p .bss) B | – |"
  echo "| conformance (+ 4 scans, vectors, semihosting) | $(section $c .text) B | $(section $c .rodata) B | $(section $c .data) | $(section $c .bss) B | $(sed -n 's/^stack high-water=\([0-9]*\) bytes/\1/p' $m4) B |"
} | block sizes
row() { sed -n "s/^cost row .*\b$1=\([0-9]*\).*/\1/p" "$m4"; }
isr() { sed -n "s/^isr .*\b$1=\([0-9]*\).*/\1/p" target/isr-mps2-an386.log; }
turns() { # log prefix → one row of the ingest table
  local l; l=$(grep "^$2 rows" "$1")
  f() { sed -n "s/.*\b$1=\([0-9]*\).*/\1/p" <<< "$l"; }
  echo "| $3 | $(f delivered) = $(f "$4") | $(f published) | $(f bit-identical) | $(f dropped) | $(f torn) |"
}
{
  echo "| program | rows delivered = ingested | turns published | run, bit-identical to the whole-scan path | dropped whole | torn |"
  echo "| --- | ---: | ---: | ---: | ---: | ---: |"
  turns target/isr-mps2-an386.log isr "\`examples/isr_ingest\` (Rust)" pushed
  turns target/c-firmware.log c-firmware "\`radarloc-capi/firmware\` (C, newlib)" ingested
  echo
  echo "One inference with the interrupt's load: $(isr network-mean) instructions (mean, Rust program)."
} | block ingest
share() { awk -v n="$1" 'BEGIN { printf "%.1f %%", 100 * n / 105000 }'; }
{
  echo "| push | instructions | of one core at 1 600 rows/s, 168 MHz |"
  echo "| --- | ---: | ---: |"
  echo "| clean row, mean / worst (the turn's last row) | $(row mean) / $(row max) | $(share "$(row mean)") / $(share "$(row max)") |"
  echo "| in the interrupt handler (\`isr_ingest\`), mean / worst | $(isr push-mean) / $(isr push-worst) | $(share "$(isr push-mean)") / $(share "$(isr push-worst)") |"
  echo "| a row after $(sed -n 's/^pub const MAX_FILL: u16 = \([0-9]*\);/\1/p' ../../radarloc-core/src/polar/placement.rs) lost rows (costliest window) | $(row gap-burst) | one push |"
  echo "| first row of a turn after the previous turn's tail was lost | $(row wrap-burst) | one push |"
  echo "| take (one image copy, interrupts masked) | $(isr take-worst) | – |"
} | block row-path
fit() { # elf region-size-bytes → used (free) for .data+.bss
  local used; used=$(( $(section "$1" .data) + $(section "$1" .bss) ))
  echo "$used B ($(( $2 - used )) B free of $2)"
}
flash() { echo "$(( $(section "$1" .text) + $(section "$1" .rodata) + $(section "$1" .vector_table) )) B of $2"; }
f405=target/stm32f405/thumbv7em-none-eabihf/release/examples
{
  echo "| part | build | flash | SRAM (.data + .bss) | CCM (.ccmram + stack) |"
  echo "| --- | --- | ---: | ---: | ---: |"
  echo "| STM32F405/407 | \`examples/stm32f405\` (arena split: 72 KiB in SRAM with rows and images, 32 KiB in CCM with the stack) | $(flash $f405/stm32f405 1048576) | $(fit $f405/stm32f405 131072) | $(section $f405/stm32f405 .ccmram) B + $(sed -n 's/^stack high-water=\([0-9]*\) bytes/\1/p' target/stm32f405.log) B of 65536 |"
  echo "| STM32F405/407 | \`examples/no_panic\` (all in SRAM, stack in CCM) | $(flash $f405/no_panic 1048576) | $(fit $f405/no_panic 131072) | – |"
  for b in "stm32h743 STM32H743 2097152 524288" "s32k344 S32K344 4194304 524288"; do
    set -- $b
    e=target/$1/thumbv7em-none-eabihf/release/examples/no_panic
    echo "| $2 | \`examples/no_panic\` | $(flash $e $3) | $(fit $e $4) | – |"
  done
} | block parts
v() { sed -n "s/^verify .*\b$1=\([0-9]*\).*/\1/p" target/verify-mps2-an386.log; }
sp=target/signed-elf/no_panic
{
  echo "| signed MICRO blob, once per boot or update | instructions (M4F, an386) | ms at 168 MHz |"
  echo "| --- | ---: | ---: |"
  echo "| SHA-256 of the $(v bytes) bytes before the trailer (RustCrypto \`sha2\`) | $(v sha256) | $(ms "$(v sha256)" 168) |"
  echo "| Ed25519 check of the trailer (\`ed25519-dalek\`, strict) | $(v ed25519) | $(ms "$(v ed25519)" 168) |"
  echo "| validation as for an unsigned blob (\`Model::micro\`) | $(v micro) | $(ms "$(v micro)" 168) |"
  echo "| **\`Model::micro_verified\`, all of it** | **$(v micro_verified)** | **$(ms "$(v micro_verified)" 168)** |"
  echo
  echo "Flash the verification adds to the integration program: $(( $(section $sp .text) + $(section $sp .rodata) - $(section $p .text) - $(section $p .rodata) )) B (\`no_panic --features signed\` against \`no_panic\`, .text + .rodata)."
} | block verify
bash ../../scripts/cmsis-compare.sh "$PWD/$m4" | block cmsis
