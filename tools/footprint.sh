#!/usr/bin/env bash
# The device program's memory footprint, measured: the size (text, data, bss) of the aarch64
# zenithd, its peak RSS on a simulated run under qemu-aarch64, the same run's peak RSS of the
# host zenithd for comparison, and the sizes of the Cortex-M7 images. Builds what is missing
# (the aarch64 preset's zenithd only, the cortex-m7 preset).
# Usage: tools/footprint.sh [FRAMES (default 20)] [HOST_BUILD_DIR (default build/host-release)]
#
# What the RSS numbers are: the peak resident set of the process (getrusage's maxrss), and its
# split shortly before the end of the run into RssAnon (heap, stacks, static buffers) and
# RssFile (program, libraries and the memory-mapped catalog, whose pages open() reads once to
# validate it). Under qemu-user the process is the emulator: its RSS holds the guest's
# memory plus qemu's own (translated code, its heap); the emulator's own share is shown as the
# RSS of qemu running an empty aarch64 program. There is no guest-only figure: the host run is
# the closest measurement of what zenithd itself keeps resident. Each run is measured without
# and (when it has been built) with the lost-in-space pattern database, which zenithd maps and
# validates at start-up.
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-20}
host_build=${2:-build/host-release}
a64=build/aarch64
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

if [ ! -x "$a64/bin/zenithd" ] || [ ! -f "$a64/share/zenith/stars.zcat" ]; then
  cmake --preset aarch64 >/dev/null
  cmake --build "$a64" --target zenithd zenith_catalog_default -j2
fi
if [ ! -x "$host_build/bin/zenithd" ]; then
  if [ "$host_build" = build/host-release ]; then cmake --preset host-release >/dev/null; fi
  cmake --build "$host_build" --target zenithd zenith_catalog_default -j2
fi
cmake --preset cortex-m7 >/dev/null
cmake --build build/cortex-m7 --target zenith_m7_core zenith_m7_identifier -j2 >/dev/null

sentence() {
  local body=$1 sum=0 i
  for ((i = 0; i < ${#body}; i++)); do
    sum=$((sum ^ $(printf '%d' "'${body:i:1}")))
  done
  printf '$%s*%02X\r\n' "$body" "$sum"
}
input="$(sentence PZEN,SET,SITE,38.5222222,121.3944444,50)$(sentence PZEN,SET,WEATHER,1013,5,0.5)"
camera="sim:utc=2011-12-14T11:53:39.343Z,lat=38.5222222,lon=121.3944444,height=50,"
camera+="pressure=1013,temperature=5,humidity=0.5,frames=100000,interval=0.05,seed=5"

# Runs a command with the serial input on stdin and prints "PEAK RssAnon RssFile" (kB): the
# peak resident set (getrusage, through /usr/bin/time) and the split of the last /proc sample
# of the process before it ended.
peak_rss() {
  printf '%s' "$input" >"$work/input"
  /usr/bin/time -f '%M' -o "$work/maxrss" "$@" <"$work/input" >/dev/null 2>"$work/log" &
  local timer=$! anon=0 file=0 child status
  while kill -0 "$timer" 2>/dev/null; do
    child=$(cat "/proc/$timer/task/$timer/children" 2>/dev/null || true)
    if [ -n "$child" ] && status=$(cat "/proc/${child%% *}/status" 2>/dev/null) &&
      grep -q '^RssAnon:' <<<"$status"; then
      anon=$(awk '/^RssAnon:/ {print $2}' <<<"$status")
      file=$(awk '/^RssFile:/ {print $2}' <<<"$status")
    fi
    sleep 0.05
  done
  if ! wait "$timer"; then
    cat "$work/log" >&2
    echo "footprint: the run failed: $*" >&2
    return 1
  fi
  echo "$(tail -n 1 "$work/maxrss") $anon $file"
}

# zenithd's arguments for a simulated run of $frames frames: the catalog $1 and, when given,
# the lost-in-space pattern database $2.
zenithd_args() {
  printf '%s\n' --camera "$camera" --serial stdio --flash "file:$work/flash" --catalog "$1" \
    --frames "$frames"
  if [ -n "${2:-}" ]; then printf '%s\n' --patterns "$2"; fi
}

# zenithd arguments for the catalog of the share folder $1 and the pattern database $2; with
# none, the catalog is linked from a folder that has no default database either.
run_args() {
  local share=$1 patterns=${2:-}
  if [ -n "$patterns" ]; then
    zenithd_args "$share/stars.zcat" "$patterns"
  else
    mkdir -p "$work/no-patterns"
    ln -sf "$(realpath "$share/stars.zcat")" "$work/no-patterns/stars.zcat"
    zenithd_args "$work/no-patterns/stars.zcat"
  fi
}

# One table row: the peak RSS of zenithd $2 with the share folder $3 and pattern database $4
# (empty: none), behind the emulator words $5...
rss_row() {
  local label=$1 program=$2 share=$3 patterns=$4 measured peak anon file
  shift 4
  mapfile -t args < <(run_args "$share" "$patterns")
  rm -f "$work/flash"
  measured=$(peak_rss "$@" "$program" "${args[@]}")
  read -r peak anon file <<<"$measured"
  printf '%-46s peak %7s   RssAnon %7s   RssFile %7s\n' "$label" "$peak" "$anon" "$file"
}

# The pattern database of each tree, if built. The file is the same on every architecture (it
# is checked against the catalog at start-up): the aarch64 run borrows the host's when its own
# tree has none and the two catalogs are the same bytes.
host_patterns=$host_build/share/zenith/patterns.zpat
[ -f "$host_patterns" ] || host_patterns=""
a64_patterns=$a64/share/zenith/patterns.zpat
if [ ! -f "$a64_patterns" ]; then
  a64_patterns=""
  if [ -n "$host_patterns" ] &&
    cmp -s "$a64/share/zenith/stars.zcat" "$host_build/share/zenith/stars.zcat"; then
    a64_patterns=$host_patterns
  fi
fi

echo "== zenithd, aarch64 (size, bytes)"
aarch64-linux-gnu-size "$a64/bin/zenithd"
echo "== zenithd, host x86-64 (size, bytes)"
size "$host_build/bin/zenithd"

echo "== peak RSS, $frames simulated frames (kB)"
emulator=(qemu-aarch64 -L /usr/aarch64-linux-gnu)
rss_row "qemu-aarch64 zenithd" "$a64/bin/zenithd" "$a64/share/zenith" "" "${emulator[@]}"
if [ -n "$a64_patterns" ]; then
  rss_row "qemu-aarch64 zenithd + pattern database" "$a64/bin/zenithd" "$a64/share/zenith" \
    "$a64_patterns" "${emulator[@]}"
fi
rss_row "host x86-64 zenithd" "$host_build/bin/zenithd" "$host_build/share/zenith" ""
if [ -n "$host_patterns" ]; then
  rss_row "host x86-64 zenithd + pattern database" "$host_build/bin/zenithd" \
    "$host_build/share/zenith" "$host_patterns"
fi
printf 'int main(void) { return 0; }\n' >"$work/empty.c"
aarch64-linux-gnu-gcc -O2 "$work/empty.c" -o "$work/empty"
qemu_measured=$(peak_rss "${emulator[@]}" "$work/empty")
read -r qemu_peak _ _ <<<"$qemu_measured"
printf '%-46s peak %7s\n' "qemu-aarch64 running an empty main()" "$qemu_peak"

if command -v valgrind >/dev/null; then
  # Frames take no heap (tests/firmware/zenithd_heap_frames.sh): what zenithd allocates is its
  # start-up, counted here by valgrind on the host program for a short run.
  echo "== heap of the host zenithd (valgrind memcheck, 2 frames; all of it at start-up)"
  for patterns in "" ${host_patterns:+"$host_patterns"}; do
    mapfile -t short_args < <(frames=2 run_args "$host_build/share/zenith" "$patterns")
    rm -f "$work/flash"
    printf '%s: ' "${patterns:-no pattern database}"
    printf '%s' "$input" | valgrind --tool=memcheck "$host_build/bin/zenithd" "${short_args[@]}" \
      2>&1 >/dev/null | sed -n 's/.*total heap usage: //p'
  done
fi
echo "== Cortex-M7 core image (bytes; bss includes .sram123 and the 32 KB stack)"
arm-none-eabi-size build/cortex-m7/tests/build_checks/cortex_m7/zenith_m7_core.elf
arm-none-eabi-size -A build/cortex-m7/tests/build_checks/cortex_m7/zenith_m7_core.elf |
  grep -E '^\.(isr_vector|text|data|bss|sram123|stack) '
echo "== Cortex-M7 star identification image (bytes; bss includes .sdram and the stack)"
arm-none-eabi-size build/cortex-m7/tests/build_checks/cortex_m7/zenith_m7_identifier.elf
