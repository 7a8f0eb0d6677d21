#!/usr/bin/env bash
# Instructions per function of one firmware image under QEMU (QEMU has no profiler): runs the
# image with `-d in_asm,exec,nochain` (every translated block's instructions, every block
# executed), multiplies each block's executions by its length and adds them up per symbol.
# The image runs as under run.sh (all its variants and frames), so divide by the frames run.
#
#   firmware/profile.sh m0            # after firmware/run.sh (or a cargo build) built it
#   PROFILE=release-o3 firmware/profile.sh m4
#   TOP=60 firmware/profile.sh m4     # rows printed (default 30)
#   firmware/profile.sh s4            # the S4 image as last built (FIXEL_S4_VARIANT=s4-none
#                                     # cargo build --profile release -p fixel-fw-s4 ...)
#
# Needs qemu-system-arm, python3, an nm that reads ARM ELF (llvm-nm, rust-nm,
# arm-none-eabi-nm) and c++filt. The trace goes through a pipe, never to disk.
set -euo pipefail
cd "$(dirname "$0")"
img=${1:?usage: profile.sh m0|m4|s4}
PROFILE=${PROFILE:-release}
case $img in
  m4|s4) target=thumbv7em-none-eabihf; machine=mps2-an386 ;;
  m0) target=thumbv6m-none-eabi; machine=microbit ;;
  *) echo "unknown image $img" >&2; exit 1 ;;
esac
elf=target/$target/$PROFILE/fixel-fw-$img
[ -f "$elf" ] || { echo "$elf missing: cargo build --profile $PROFILE -p fixel-fw-$img --target $target" >&2; exit 1; }
NM=""
for t in llvm-nm rust-nm arm-none-eabi-nm; do command -v "$t" >/dev/null && { NM=$t; break; }; done
[ -n "$NM" ] || { echo "need llvm-nm, rust-nm or arm-none-eabi-nm" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkfifo "$work/trace"
mkdir -p target/fw-out
# Block start -> length (from in_asm), block start -> executions (from exec), as hex strings.
awk '
  /^IN:/ { inblk = 1; start = ""; n = 0; next }
  inblk && /^0x[0-9a-f]+:/ { if (start == "") start = substr($1, 3, length($1) - 3); n++; next }
  inblk && /^$/ { if (start != "") size[start] = n; inblk = 0; next }
  /^Trace/ { split($0, a, "["); split(a[2], b, "/"); cnt[b[2]]++ }
  END { for (p in cnt) print p, cnt[p] * size[p] }' <"$work/trace" >"$work/blocks" &
reader=$!
timeout "${TIMEOUT:-900}" qemu-system-arm -machine "$machine" -nographic -monitor none \
  -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
  -d in_asm,exec,nochain -D "$work/trace" -kernel "$elf" >"$work/out" 2>&1 || true
wait "$reader"
grep -q '^done: ok' "$work/out" || { cat "$work/out" >&2; echo "the image did not finish" >&2; exit 1; }
"$NM" -n --defined-only "$elf" | awk '$2 ~ /^[tTwW]$/ { print $1, $3 }' >"$work/syms"
python3 - "$work" "${TOP:-30}" <<'PY'
import bisect, subprocess, sys
work, top = sys.argv[1], int(sys.argv[2])
syms = [l.split() for l in open(f"{work}/syms")]
addrs = [int(a, 16) & ~1 for a, _ in syms]
names = [n for _, n in syms]
total = {}
for line in open(f"{work}/blocks"):
    pc, n = line.split()
    i = bisect.bisect_right(addrs, int(pc, 16) & ~1) - 1
    name = names[i] if i >= 0 else "?"
    total[name] = total.get(name, 0) + int(n)
keys = sorted(total, key=lambda k: -total[k])
demangled = subprocess.run(["c++filt"], input="\n".join(keys), capture_output=True, text=True).stdout.split("\n")
everything = sum(total.values())
print(f"| instructions | share | function |\n|---:|---:|---|")
for k, d in list(zip(keys, demangled))[:top]:
    print(f"| {total[k]} | {100 * total[k] / everything:.1f} % | `{d[:120]}` |")
print(f"| {everything} | 100 % | all |")
PY
