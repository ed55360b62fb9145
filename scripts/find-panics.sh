#!/usr/bin/env bash
# Lists every call into the panic machinery left in an optimized firmware,
# each with its inlined source chain. Empty output (and a linking no_panic
# build) means none.
#
#   bash scripts/find-panics.sh           # builds examples/no_panic (MICRO, unsigned boot)
#   bash scripts/find-panics.sh ELF       # an ELF built with `find-panics` (e.g. the signed boot)
set -euo pipefail
cd "$(dirname "$0")/../tests/firmware"
if [ $# -ge 1 ]; then
  elf=$1
else
  source ../../scripts/lib/firmware-build.sh
  fw_build --release --example no_panic --features find-panics -q
  elf=target/thumbv7em-none-eabihf/release/examples/no_panic
fi
bin="$(rustc --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin"
"$bin/llvm-objdump" -d --demangle "$elf" |
  awk '/^[0-9a-f]+ <.*>:$/ { fn = $0; next }
       /\tbl\t/ {
         target = $0; sub(/.*</, "", target); sub(/>.*/, "", target)
         if (target ~ /^core::(panicking|slice::.*_fail|option::unwrap_failed|result::unwrap_failed|option::expect_failed)/ && fn !~ /<core::/) {
           sub(":", "", $1); print $1
         }
       }' |
  while read -r addr; do
    echo "== call at 0x$addr"
    addr2line -e "$elf" -f -i -C "0x$addr" | paste - - | grep -v '/rustc/' | awk '{ print "   " $NF "  " $1 }'
  done
