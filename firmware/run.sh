#!/usr/bin/env bash
# Builds both fixel firmware images, runs them under QEMU with a deterministic instruction
# counter (-icount shift=0: 1 instruction = 1 ns of virtual time) and prints Markdown tables of
# flash/RAM use and instructions per frame and per shaded pixel.
#
#   firmware/run.sh                      # opt-level "s" (profile `release`)
#   PROFILE=release-o3 firmware/run.sh   # opt-level 3
#   TIMEOUT=900 firmware/run.sh          # seconds per QEMU run (default 600)
#   FIXEL_FW_M0_RAM_KB=32 firmware/run.sh # diagnostic: link and run the M0 image with 32 KB of
#                                        # RAM to measure what an image that does not fit needs
#   SIZE_TOOLS=none firmware/run.sh      # force the readelf fallback for section sizes
#
# Progress and the raw firmware output go to stderr (and target/fw-out/<image>.log); the tables
# go to stdout. Bit-identity with the host renderer is checked by `cargo test -p fixel-tests-repo
# firmware` in the repository root, not here.
set -euo pipefail
cd "$(dirname "$0")"
PROFILE=${PROFILE:-release}
TIMEOUT=${TIMEOUT:-600}

# image  target                 machine     RAM budget (bytes)
IMAGES=(
  "m4 thumbv7em-none-eabihf mps2-an386 65536"
  "m0 thumbv6m-none-eabi   microbit   16384"
)

command -v qemu-system-arm >/dev/null || {
  echo "qemu-system-arm not found: apt-get install -y qemu-system-arm" >&2; exit 1; }
for t in thumbv7em-none-eabihf thumbv6m-none-eabi; do
  [ -d "$(rustc --print sysroot)/lib/rustlib/$t" ] || {
    echo "Rust target $t missing: rustup target add $t" >&2; exit 1; }
done

# Section sizes: sections ELF, sec SECTIONS NAME (sizes.sh).
source ./sizes.sh

mkdir -p target/fw-out
FAILED=0
MEM_ROWS=""
INS_ROWS=""
LOOP_ROWS=""
for spec in "${IMAGES[@]}"; do
  read -r img target machine budget <<<"$spec"
  pkg=fixel-fw-$img
  echo "== $img: cargo build --profile $PROFILE -p $pkg --target $target" >&2
  cargo build --quiet --profile "$PROFILE" -p "$pkg" --target "$target"
  elf=target/$target/$PROFILE/$pkg
  log=target/fw-out/$img.log
  echo "== $img: qemu-system-arm -machine $machine (icount shift=0) $elf" >&2
  extra=()
  if [ "$img" = m0 ] && [ -n "${FIXEL_FW_M0_RAM_KB:-}" ]; then
    extra=(-global "nrf51-soc.sram-size=$((FIXEL_FW_M0_RAM_KB * 1024))")
  fi
  set +e
  timeout "$TIMEOUT" qemu-system-arm -machine "$machine" "${extra[@]}" -nographic -monitor none \
    -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
    -kernel "$elf" >"$log" 2>&1
  status=$?
  set -e
  cat "$log" >&2
  if [ $status -ne 0 ] || ! grep -q '^done: ok' "$log"; then
    why=$(grep -m1 -E '^FAIL|^qemu: fatal' "$log" || true)
    case $why in *Lockup*) why+=" (stack overflow? FIXEL_FW_M0_RAM_KB=32 measures the need)" ;; esac
    echo "FAILED: $img exited with status $status (log: firmware/$log)" >&2
    MEM_ROWS+="| $img ($machine) | FAILED (status $status): ${why:-see firmware/$log} | | | | | |"$'\n'
    FAILED=1
    continue
  fi

  s=$(sections "$elf")
  text=$(sec "$s" .text); rodata=$(sec "$s" .rodata); vt=$(sec "$s" .vector_table)
  data=$(sec "$s" .data); bss=$(( $(sec "$s" .bss) + $(sec "$s" .uninit) ))
  flash=$((vt + text + rodata + data))
  stack=$(awk '/^stack high-water/ { print $3 }' "$log")
  buffers=$(sed -n 's/.*(band buffers \([0-9]*\) bytes.*/\1/p' "$log")
  ram=$((data + bss + stack))
  linked=$(sed -n 's/.*, RAM \([0-9]*\) bytes,.*/\1/p' "$log")
  note=""
  [ "$linked" -ne "$budget" ] && note=" (diagnostic build linked for $linked)"
  [ "$ram" -gt "$budget" ] && note+=" **over budget**"
  MEM_ROWS+="| $img ($machine) | $text | $rodata | $flash | $data + $bss | $stack (bands $buffers) | **$ram** / $budget ($((ram * 100 / budget)) %)$note |"$'\n'

  # frame N VARIANT hash H insns T flush F geometry G raster R shaded S tiles N raster/px X render/px Y
  while read -r variant; do
    row=$(awk -v v="$variant" '
      $1 == "frame" && $3 == v {
        for (i = 4; i < NF; i += 2) f[$i] = $(i + 1)
        render = f["insns"] - f["flush"]
        cells = cells " | " render
        if ($2 == 0) {
          first = sprintf("| %s | %s | %s | %s | %.1f | %.1f |", f["flush"], f["insns"], f["geometry"], f["shaded"], render / f["shaded"], f["raster"] / f["shaded"])
        }
      }
      END { print cells " " first }' "$log")
    INS_ROWS+="| $img | $variant$row"$'\n'
  done < <(awk '$1 == "frame" { print $3 }' "$log" | awk '!seen[$0]++')

  # pixel-loop VARIANT full N half N pixels N per-px X
  LOOP_ROWS+=$(awk -v img="$img" '$1 == "pixel-loop" && $3 == "full" {
    printf "| %s | %s | %s | %s | %s | **%s** |\n", img, $2, $4, $6, $8, $10 }' "$log")
done

opt=$(awk -v p="$PROFILE" '
  $0 ~ "^\\[profile\\." p "\\]" { inp = 1; next } /^\[/ { inp = 0 }
  inp && $1 == "opt-level" { print $3 }' Cargo.toml)
[ -n "$opt" ] || opt="?"
echo
echo "Profile \`$PROFILE\` (opt-level $opt), QEMU $(qemu-system-arm --version | awk 'NR == 1 { print $4 }'), -icount shift=0; sizes by ${SIZE_TOOL:-readelf}."
echo
echo "| image | .text | .rodata | flash (vectors+.text+.rodata+.data) | RAM .data + .bss | stack high-water | RAM total / budget |"
echo "|---|---:|---:|---:|---:|---:|---:|"
printf '%s' "$MEM_ROWS"
echo
echo "Instructions per frame excluding the flush (the harness's sink: hashing and semihosting copy), then frame 0 in detail."
echo
echo "| image | variant | frame 0 | frame 50 | frame 100 | frame 150 | flush (f0) | total (f0) | geometry (f0) | shaded px (f0) | insns/shaded px (f0) | raster insns/shaded px (f0) |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
printf '%s' "$INS_ROWS"
# Speed targets of frame 0 (instructions excluding the flush): absolute, or relative to the
# image's screen-linear Gouraud frame.
TARGETS="m4 flat 1400000
m4 gouraud 2500000
m4 gouraud-every16 x1.25
m4 gouraud-exact x1.6
m0 flat 12000000"
echo
echo "Targets for frame 0 (instructions excluding the flush; x: times the image's gouraud frame 0)."
echo
echo "| image | variant | frame 0 | target | met |"
echo "|---|---|---:|---:|---|"
awk -F'|' -v targets="$TARGETS" '
  { gsub(/ /, "", $2); gsub(/ /, "", $3); gsub(/ /, "", $4); f0[$2 " " $3] = $4 }
  END {
    n = split(targets, t, "\n")
    for (i = 1; i <= n; i++) {
      split(t[i], w, " ")
      key = w[1] " " w[2]
      if (!(key in f0)) continue
      goal = w[3]
      shown = goal
      if (substr(goal, 1, 1) == "x") {
        base = f0[w[1] " gouraud"]
        goal = substr(goal, 2) * base
        shown = sprintf("%s (%d)", w[3], goal)
      }
      printf "| %s | %s | %s | %s | %s |\n", w[1], w[2], f0[key], shown, (f0[key] + 0 <= goal + 0) ? "met" : "**not met**"
    }
  }' <<<"$INS_ROWS"
if [ -n "$LOOP_ROWS" ]; then
  echo
  echo "Pixel loops: a full-screen quad and its left half (same bands, triangles and rows), rendered like S2 into a counting sink; the difference of their instruction counts over the difference of their pixels is the cost per pixel of the raster inner loops alone."
  echo
  echo "| image | variant | full quad | half quad | pixel difference | insns per pixel |"
  echo "|---|---|---:|---:|---:|---:|"
  printf '%s\n' "$LOOP_ROWS"
fi
exit $FAILED
