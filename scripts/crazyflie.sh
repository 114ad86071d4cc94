#!/usr/bin/env bash
# The Crazyflie out-of-tree controller (examples/c/crazyflie), end to end, against a
# crazyflie-firmware checkout (its submodules initialized; arm-none-eabi-gcc, swig, and a
# Python with numpy, pytest, pyyaml and setuptools):
#   1. the core's staticlib for the Crazyflie (thumbv7em-none-eabihf) and for the host;
#   2. the cf2 firmware with the controller, in the firmware's own out-of-tree build
#      (output in examples/c/crazyflie/build: oot.mk fixes it there);
#   3. the controller's flash and RAM in that firmware, and the firmware's size report;
#   4. the firmware's host Python bindings with the controller added, built in
#      target/crazyflie/bindings from a copy of the SWIG interface (the checkout is not
#      edited: this script checks that its `git status` is unchanged);
#   5. the firmware's own test_python and examples/c/crazyflie/test_python under pytest.
# Exits 0 only if all of it succeeds.
#
#   PYTHON=/path/to/venv/bin/python scripts/crazyflie.sh /path/to/crazyflie-firmware
set -euo pipefail

fw=$(cd "${1:?usage: scripts/crazyflie.sh FIRMWARE_DIR}" && pwd)
root=$(cd "$(dirname "$0")/.." && pwd)
python=${PYTHON:-python3}
oot="$root/examples/c/crazyflie"
work="$root/target/crazyflie"
mkdir -p "$work"
fw_status_before=$(git -C "$fw" status --porcelain)

fail_with_log() {
  echo "FAILED: $1 (last lines of $2):" >&2
  tail -40 "$2" >&2
  exit 1
}

echo "== 1. hybrid-core-c staticlibs"
cargo build -q -p hybrid-core-c --target thumbv7em-none-eabihf --release \
  --manifest-path "$root/Cargo.toml"
cargo build -q -p hybrid-core-c --release --manifest-path "$root/Cargo.toml"
arm_lib="$root/target/thumbv7em-none-eabihf/release/libhybrid_core_c.a"
host_lib="$root/target/release/libhybrid_core_c.a"
ls -l "$arm_lib" "$host_lib"

echo "== 2. cf2 firmware with the hybrid controller (CONFIG_CONTROLLER_OOT=y)"
make -C "$oot" CRAZYFLIE_BASE="$fw" HYBRID_LIB="$arm_lib" cf2_defconfig \
  > "$work/defconfig.log" 2>&1 || fail_with_log "make cf2_defconfig" "$work/defconfig.log"
make -C "$oot" CRAZYFLIE_BASE="$fw" HYBRID_LIB="$arm_lib" -j2 \
  > "$work/firmware.log" 2>&1 || fail_with_log "firmware build" "$work/firmware.log"
elf="$oot/build/cf2.elf"
echo "built $elf ($(grep -c ' CC ' "$work/firmware.log" || true) C files compiled, $(grep -ci 'warning' "$work/firmware.log" || true) warnings; log $work/firmware.log)"
grep -i 'warning' "$work/firmware.log" || true
entry_points=$(arm-none-eabi-nm "$elf" | grep -cE ' T controllerOutOfTree(Init|Test)?$' || true)
[[ $entry_points -eq 3 ]] || { echo "controllerOutOfTree{Init,Test,} missing from $elf" >&2; exit 1; }

echo "== 3. sizes"
echo "-- the controller's objects (before --gc-sections):"
arm-none-eabi-size "$oot/src/controller_hybrid.o" "$oot/src/hybrid_cf_frames.o"
echo "-- in cf2.elf: the sections the final link kept from $oot/built-in.o"
echo "   (the two objects above + the archive members they pulled from libhybrid_core_c.a):"
"$python" - "$oot/build/cf2.map" "$oot/built-in.o" "$oot/src/controller_hybrid.o" "$oot/src/hybrid_cf_frames.o" <<'PY'
import subprocess, sys
from collections import Counter
map_file, built_in, *objects = sys.argv[1:]
c_sections = set()
for o in objects:
    out = subprocess.run(["arm-none-eabi-readelf", "-S", "-W", o], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        parts = line.replace("[ ", "[").split()
        if len(parts) > 2 and parts[0].startswith("[") and parts[1].startswith("."):
            c_sections.add(parts[1])
lines = open(map_file).read().splitlines()
start = next(i for i, l in enumerate(lines) if l.startswith("Linker script and memory map"))
kept, pending = [], None
for line in lines[start:]:
    p = line.split()
    if len(p) == 1 and p[0].startswith("."):
        pending = p[0]
        continue
    if len(p) == 4 and p[3] == built_in and p[1].startswith("0x"):
        kept.append((p[0], int(p[1], 16), int(p[2], 16)))
    elif len(p) == 3 and pending and p[2] == built_in and p[0].startswith("0x"):
        kept.append((pending, int(p[0], 16), int(p[1], 16)))
    pending = None
def region(sec):
    if sec.startswith((".text", ".rodata", ".ARM.ex")):
        return "flash"
    if sec.startswith(".data"):
        return "data"
    if sec.startswith(".bss") or sec == "COMMON":
        return "bss"
    return None  # debug info, .param/.log tables (counted by the firmware's own report)
total = {"c": Counter(), "rust": Counter()}
for sec, addr, size in kept:
    r = region(sec)
    if r is None or addr == 0:
        continue
    origin = "c" if sec in c_sections and not sec.startswith(".rodata.str") else "rust"
    total[origin][r] += size
for name, label in (("c", "controller C (controller_hybrid.o, hybrid_cf_frames.o)"),
                    ("rust", "hybrid core (libhybrid_core_c.a members, merged strings)")):
    t = total[name]
    print(f"   {label}: flash {t['flash'] + t['data']} B (code+rodata {t['flash']}, data {t['data']}), RAM {t['data'] + t['bss']} B (data {t['data']}, bss {t['bss']})")
f = sum(t["flash"] + t["data"] for t in total.values())
r = sum(t["data"] + t["bss"] for t in total.values())
print(f"   controller total: flash {f} B, RAM {r} B (static; the stabilizer task's stack is not counted)")
PY
echo "-- the largest hybrid symbols in cf2.elf (arm-none-eabi-nm -S):"
arm-none-eabi-nm -S --size-sort -C "$elf" \
  | grep -Ei 'hybrid|controllerOutOfTree|libm|compiler_builtins' | tail -12 | sed 's/^/   /'
echo "   panic symbols in cf2.elf: $(arm-none-eabi-nm "$elf" | grep -ci 'panic' || true)"
echo "-- stack, a static estimate (prologues' push/vpush/sub sp along direct calls, from"
echo "   arm-none-eabi-objdump -d); the stabilizer task's stack, from the firmware's config:"
grep -hE '#define (STABILIZER_TASK_STACKSIZE|FREERTOS_MIN_STACK_SIZE) ' "$fw/src/config/config.h" \
  | sed 's/^/   /'
echo "   (words of 4 B)"
arm-none-eabi-objdump -d --no-show-raw-insn "$elf" > "$work/cf2.dis"
"$python" - "$work/cf2.dis" <<'PY'
import re, sys
from collections import defaultdict
funcs, cur = {}, None
for line in open(sys.argv[1]):
    m = re.match(r"^([0-9a-f]+) <(.+)>:$", line)
    if m:
        cur = m.group(2)
        funcs[cur] = []
    elif cur and line.startswith(" "):
        funcs[cur].append(line.strip())
def frame(ins):
    size = 0
    for i in ins[:40]:
        p = i.split("\t")
        if len(p) < 2:
            continue
        op, args = p[1].strip(), (p[2] if len(p) > 2 else "")
        if op.startswith("push") or (op.startswith("stmdb") and "sp!" in args):
            size += 4 * len(args.split(","))
        elif op.startswith("vpush"):
            regs = re.search(r"\{(.*)\}", args).group(1)
            if "-" in regs:
                a, b = (int(x[1:]) for x in regs.split("-"))
                n = b - a + 1
            else:
                n = len(regs.split(","))
            size += (8 if "d" in regs else 4) * n
        elif op.startswith("sub") and re.match(r"sp, (sp, )?#", args):
            size += int(re.search(r"#(\d+)", args).group(1))
    return size
calls = defaultdict(set)
for f, ins in funcs.items():
    for i in ins:
        m = re.search(r"\b(bl|blx|b\.w|b)\s+[0-9a-f]+ <([^>+]+)>", i)
        if m and m.group(2) != f and m.group(2) in funcs:
            calls[f].add(m.group(2))
def depth(f, excluded, stack=()):
    if f in stack or f in excluded:
        return 0
    return frame(funcs[f]) + max([depth(c, excluded, stack + (f,)) for c in calls[f]] + [0])
sincos = {f for f in funcs if "sincosf" in f}
above = frame(funcs["stabilizerTask"]) + frame(funcs["controller"])
step = depth("controllerOutOfTree", sincos | {"apply"})
retune = depth("controllerOutOfTree", sincos)
every = depth("controllerOutOfTree", set())
print(f"   controllerOutOfTree and below: {step} B per tick, {retune} B on a tick that applies a changed")
print(f"   hybrid parameter ({every} B counting libm's sincosf, which only a yaw weight < 1 calls: ours is 1);")
print(f"   + {above} B of stabilizerTask and controller(); controllerPid for comparison: {depth('controllerPid', set())} B")
PY
echo "-- the whole firmware (its own report, then arm-none-eabi-size):"
grep -E '^(Flash|RAM|CCM) ' "$work/firmware.log" | sed 's/^/   /'
arm-none-eabi-size "$elf" | sed 's/^/   /'

echo "== 4. host Python bindings with the controller (in $work/bindings)"
bw="$work/bindings"
rm -rf "$bw"
mkdir -p "$bw/build/include/generated" "$bw/lib"
# Read-only sources by symlink; what setup.py and pytest read relative to the firmware root
# (bindings/, test_python/ with its fixtures) copied, so nothing is written into the checkout.
ln -s "$fw/src" "$bw/src"
ln -s "$fw/vendor" "$bw/vendor"
ln -s "$fw/tools" "$bw/tools"
cp -r "$fw/bindings" "$bw/bindings"
cp -r "$fw/test_python" "$bw/test_python"
# The configuration of the firmware just built (cf2_defconfig + CONFIG_CONTROLLER_OOT).
cp "$oot/build/include/generated/autoconf.h" "$bw/build/include/generated/"
cat "$fw/bindings/cffirmware.i" "$oot/bindings/controller_hybrid.i" > "$bw/build/cffirmware_hybrid.i"
mod=src/modules/interface
fw_inc=("-I$mod" "-I$mod/controller" "-I$mod/kalman_core" "-I$mod/outlierfilter"
        -Isrc/hal/interface -Isrc/utils/interface/lighthouse -Isrc/utils/interface
        -Ibuild/include/generated -Isrc/config -Isrc/drivers/interface -Isrc/platform/interface
        -Ivendor/CMSIS/CMSIS/DSP/Include -Ivendor/CMSIS/CMSIS/Core/Include)
(
  cd "$bw"
  # the swig call of the firmware's `make bindings_python`, plus our header's directory
  swig -python "-I$mod" -Isrc/hal/interface -Isrc/utils/interface "-I$mod/controller" \
    -Isrc/platform/interface "-I$mod/outlierfilter" "-I$mod/kalman_core" -I"$oot/src" \
    -o build/cffirmware_wrap.c build/cffirmware_hybrid.i
  # the controller for the host, with setup.py's flags, into a small archive
  for src in controller_hybrid hybrid_cf_frames; do
    # (-Wno-unused-const-variable: the firmware's PARAM_GROUP_START leaves an unused
    # static const table in UNIT_TEST_MODE)
    ${CC:-gcc} -fPIC -O2 -fno-strict-aliasing -Wno-address-of-packed-member -DUNIT_TEST_MODE \
      -Wall -Wextra -Werror -Wdouble-promotion -Wno-unused-const-variable "${fw_inc[@]}" \
      -I"$root/crates/hybrid-core-c/include" -I"$oot/src" -c "$oot/src/$src.c" -o "lib/$src.o"
  done
  ar rcs lib/libcontroller_hybrid.a lib/controller_hybrid.o lib/hybrid_cf_frames.o
  # a copy of the archive alone: target/release also holds the cdylib, which -l would prefer
  cp "$host_lib" lib/
  # the firmware's own setup.py; libraries follow the objects on the link line. The host
  # staticlib links std: the native libraries `--print native-static-libs` lists.
  "$python" bindings/setup.py build_ext --inplace -I "$oot/src" -L lib \
    -l "controller_hybrid,hybrid_core_c,gcc_s,util,rt,pthread,m,dl,c"
) > "$work/bindings.log" 2>&1 || fail_with_log "bindings build" "$work/bindings.log"
(cd "$bw" && PYTHONPATH=build PYTHONDONTWRITEBYTECODE=1 "$python" -c \
  "import cffirmware as c; c.controllerOutOfTreeInit(); assert c.controllerOutOfTreeTest()") \
  || { echo "the bindings do not import" >&2; exit 1; }
echo "built $(ls "$bw"/build/_cffirmware*.so) (log $work/bindings.log)"

echo "== 5. pytest: the firmware's test_python + test_controller_hybrid.py"
printf '[pytest]\n' > "$bw/pytest.ini"
set +e
(cd "$bw" && PYTHONPATH=build PYTHONDONTWRITEBYTECODE=1 "$python" -m pytest -p no:cacheprovider \
  -c "$bw/pytest.ini" --rootdir "$bw" -q test_python "$oot/test_python/test_controller_hybrid.py") \
  > "$work/pytest.log" 2>&1
pytest_rc=$?
set -e
tail -25 "$work/pytest.log"

fw_status_after=$(git -C "$fw" status --porcelain)
if [[ "$fw_status_before" != "$fw_status_after" ]]; then
  echo "the firmware checkout changed:" >&2
  diff <(echo "$fw_status_before") <(echo "$fw_status_after") >&2 || true
  exit 1
fi

echo "== summary"
echo "firmware commit: $(git -C "$fw" rev-parse HEAD)"
echo "pytest: $(tail -1 "$work/pytest.log")"
if [[ $pytest_rc -ne 0 ]]; then
  echo "FAILED: pytest exited $pytest_rc (log $work/pytest.log)" >&2
  exit 1
fi
echo "OK"
