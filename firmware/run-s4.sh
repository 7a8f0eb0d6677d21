#!/usr/bin/env bash
# S4 `effects-240` on the Cortex-M4F (QEMU mps2-an386, 64 KB of RAM): links one image per
# variant, each with a scene renderer compiled for exactly the variant's features
# (FIXEL_S4_VARIANT, see s4/build.rs), and the seven-variant image that
# tests-repo/tests/firmware.rs checks against the host; runs each under QEMU with a
# deterministic instruction counter and prints Markdown tables: flash and RAM per variant,
# instructions per frame, what each effect adds over the variant without it, and the targets.
#
#   firmware/run-s4.sh                     # opt-level "s" (profile `release`)
#   TIMEOUT=900 firmware/run-s4.sh         # seconds per QEMU run (default 600)
#
# Every variant image must print the frame hashes of the seven-variant image (whose frames the
# host test compares byte for byte): a renderer compiled for fewer features draws the same
# pixels. Progress goes to stderr, the logs to target/fw-out/s4/; the tables go to stdout.
set -euo pipefail
cd "$(dirname "$0")"
PROFILE=${PROFILE:-release}
TIMEOUT=${TIMEOUT:-600}
TARGET=thumbv7em-none-eabihf
BUDGET_RAM=65536
BUDGET_FLASH=393216
VARIANTS=(s4-all s4-no-shadow s4-no-reflection s4-no-transparency s4-no-texture s4-no-phong s4-none)

command -v qemu-system-arm >/dev/null || {
  echo "qemu-system-arm not found: apt-get install -y qemu-system-arm" >&2; exit 1; }
source ./sizes.sh
out=target/fw-out/s4
mkdir -p "$out"

# build NAME VARIANT -> $out/NAME.elf
build() {
  echo "== s4 $1: FIXEL_S4_VARIANT=$2 cargo build --profile $PROFILE -p fixel-fw-s4" >&2
  FIXEL_S4_VARIANT=$2 cargo build --quiet --profile "$PROFILE" -p fixel-fw-s4 --target "$TARGET"
  cp "target/$TARGET/$PROFILE/fixel-fw-s4" "$out/$1.elf"
}
# run NAME -> $out/NAME.log; fails unless the image reports done: ok
run() {
  echo "== s4 $1: qemu-system-arm -machine mps2-an386 (icount shift=0)" >&2
  local status=0
  timeout "$TIMEOUT" qemu-system-arm -machine mps2-an386 -nographic -monitor none \
    -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
    -kernel "$out/$1.elf" >"$out/$1.log" 2>&1 || status=$?
  if [ $status -ne 0 ] || ! grep -q '^done: ok' "$out/$1.log"; then
    cat "$out/$1.log" >&2
    echo "s4 $1 failed under QEMU (status $status)" >&2
    exit 1
  fi
}
# field LOG VARIANT FRAME KEY: the value after KEY on the frame line
field() {
  awk -v v="$2" -v f="$3" -v k="$4" '$1 == "frame" && $2 == f && $3 == v {
    for (i = 4; i < NF; i++) if ($i == k) print $(i + 1) }' "$1"
}
# module_bytes ELF PATTERN: bytes of the symbols whose demangled name matches PATTERN (code
# that stayed out of line; inlined code is counted in .text only)
module_bytes() {
  if command -v llvm-nm >/dev/null; then
    llvm-nm -C -S --radix=d --defined-only "$1" | awk -v p="$2" 'NF >= 4 && $0 ~ p { s += $2 }
      END { print s + 0 }'
  else
    echo n/a
  fi
}

# QEMU writes the frame files relative to its working directory: the runs start in $out.
mkdir -p "$out/target/fw-out"
build union ""
(cd "$out" && out=. run union)
for v in "${VARIANTS[@]}"; do
  build "$v" "$v"
  (cd "$out" && out=. run "$v")
done

MEM_ROWS="" INS_ROWS="" FAILED=0
declare -A TEXT FLASH RAM INSNS
for v in "${VARIANTS[@]}"; do
  log=$out/$v.log
  for f in 0 50 100 150; do
    a=$(field "$log" "$v" $f hash); b=$(field "$out/union.log" "$v" $f hash)
    if [ -z "$a" ] || [ "$a" != "$b" ]; then
      echo "s4 $v frame $f: hash $a, the seven-variant image's $b" >&2; FAILED=1
    fi
  done
  s=$(sections "$out/$v.elf")
  text=$(sec "$s" .text); rodata=$(sec "$s" .rodata); vt=$(sec "$s" .vector_table)
  data=$(sec "$s" .data); bss=$(( $(sec "$s" .bss) + $(sec "$s" .uninit) ))
  flash=$((vt + text + rodata + data))
  stack=$(awk '/^stack high-water/ { print $3 }' "$log")
  buffers=$(field "$log" "$v" 0 buffers)
  ram=$((data + bss + stack))
  TEXT[$v]=$text FLASH[$v]=$flash RAM[$v]=$ram
  MEM_ROWS+="| m4 | $v | $text | $rodata | $flash | $((data + bss)) | $stack (scene buffers $buffers) | **$ram** / $BUDGET_RAM ($((ram * 100 / BUDGET_RAM)) %) |"$'\n'
  row="| m4 | $v |"
  for f in 0 50 100 150; do row+=" $(field "$log" "$v" $f raster) |"; done
  INSNS[$v]=$(field "$log" "$v" 0 raster)
  plan=$(field "$log" "$v" 0 plan); shaded=$(field "$log" "$v" 0 shaded)
  texels=$(field "$log" "$v" 0 shadow-texels)
  row+=" $plan | $shaded | $texels | $(awk -v a="${INSNS[$v]}" -v b="$shaded" 'BEGIN { printf "%.0f", a / b }') |"
  INS_ROWS+="$row"$'\n'
done

echo
echo "## S4 on the Cortex-M4F (\`firmware/run-s4.sh\`)"
echo
echo "One image per variant, each with the scene renderer compiled for exactly the variant's features (\`FIXEL_S4_VARIANT\`), 64 KB of RAM; every variant image printed the frame hashes of the seven-variant image that \`tests-repo/tests/firmware.rs\` compares with the host. Instructions exclude the flush and include \`Plan::new\`. The symbols column sums the out-of-line symbols whose demangled names match the effect's code (\`llvm-nm\`; inlined code is counted in \`.text\` only)."
echo
echo "#### S4 on the Cortex-M4F: memory ($PROFILE)"
echo
echo "| image | variant | .text | .rodata | flash (vectors+.text+.rodata+.data) | RAM .data + .bss | stack high-water | RAM total / budget |"
echo "|---|---|---:|---:|---:|---:|---:|---:|"
printf '%s' "$MEM_ROWS"
echo
echo "#### S4 on the Cortex-M4F: instructions per frame, without the flush ($PROFILE)"
echo
echo "| image | variant | frame 0 | frame 50 | frame 100 | frame 150 | of it Plan::new (f0) | shaded px (f0) | shadow texels written (f0) | insns/shaded px (f0) |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"
printf '%s' "$INS_ROWS"
echo
echo "#### S4: what each effect adds (s4-all against the variant without it; frame 0)"
echo
echo "| effect | .text | flash | RAM | instructions | its out-of-line symbols: with / without |"
echo "|---|---:|---:|---:|---:|---:|"
for e in "shadow:s4-no-shadow:shade::shadow" "reflection:s4-no-reflection:shade::cubemap" \
         "transparency:s4-no-transparency:blend_over|order::" "texture:s4-no-texture:shade::texture" \
         "phong:s4-no-phong:evaluate_q8"; do
  IFS=: read -r name without pattern <<<"$e"
  printf "| %s | %d | %d | %d | %d | %s / %s |\n" "$name" \
    $((TEXT[s4-all] - TEXT[$without])) $((FLASH[s4-all] - FLASH[$without])) \
    $((RAM[s4-all] - RAM[$without])) $((INSNS[s4-all] - INSNS[$without])) \
    "$(module_bytes "$out/s4-all.elf" "$pattern")" "$(module_bytes "$out/$without.elf" "$pattern")"
done
echo
echo "#### S4 targets (frame 0)"
echo
echo "| variant | figure | measured | target | met |"
echo "|---|---|---:|---:|---|"
met() { [ "$1" -le "$2" ] && echo met || echo "**not met**"; }
echo "| s4-all | RAM total | ${RAM[s4-all]} | $BUDGET_RAM | $(met "${RAM[s4-all]}" $BUDGET_RAM) |"
echo "| s4-all | flash | ${FLASH[s4-all]} | $BUDGET_FLASH | $(met "${FLASH[s4-all]}" $BUDGET_FLASH) |"
echo "| s4-all | instructions | ${INSNS[s4-all]} | 15000000 | $(met "${INSNS[s4-all]}" 15000000) |"
echo "| s4-none | instructions | ${INSNS[s4-none]} | 4000000 | $(met "${INSNS[s4-none]}" 4000000) |"
exit $FAILED
