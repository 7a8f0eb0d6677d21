# Sourced by run.sh and run-s4.sh.
# Section sizes: first tool found of rust-size (cargo-binutils), llvm-size, arm-none-eabi-size
# (all "-A -d": name, size, address), else readelf (binutils reads ARM ELF on any host).
SIZE_TOOL=""
for t in ${SIZE_TOOLS-rust-size llvm-size arm-none-eabi-size}; do
  if command -v "$t" >/dev/null; then SIZE_TOOL=$t; break; fi
done
if [ -z "$SIZE_TOOL" ] && ! command -v readelf >/dev/null; then
  echo "need one of rust-size, llvm-size, arm-none-eabi-size or readelf" >&2; exit 1
fi
# sections ELF -> "name size" lines (decimal)
sections() {
  if [ -n "$SIZE_TOOL" ]; then
    "$SIZE_TOOL" -A -d "$1" | awk 'NF == 3 && $1 ~ /^\./ { print $1, $2 }'
  else
    readelf -SW "$1" | sed -n 's/^ *\[ *[0-9]*\] *//p' |
      while read -r name _type _addr _off size _rest; do
        case $name in .*) echo "$name $((16#$size))" ;; esac
      done
  fi
}
sec() { awk -v n="$2" '$1 == n { s += $2 } END { print s + 0 }' <<<"$1"; }

