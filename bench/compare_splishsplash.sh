#!/bin/bash
# Side-by-side timing on this machine, in one session: SPlisHSPlasH (its PyPI wheel, WCSPH and
# DFSPH) and `sphlab run` on the same case at the same spacing, to the same time, on the same
# number of threads. Two cases (CASE):
#   dam_break (default): the 2D Koshizuka & Oka dam break, dx = L/N (cases/dam_break.toml);
#   dam_break_3d: the 3D MARIN dam break with a box, SPHERIC Test 2 (cases/dam_break_3d.toml), dx = DX.
# Not part of CI: it installs a Python package and takes several minutes (2D at N = 80 on 2 cores:
# SPlisHSPlasH WCSPH ~70-80 s, DFSPH ~14-16 s, sphlab ~25 s).
#
# usage: bench/compare_splishsplash.sh [OUTDIR]        (default OUTDIR: out/compare_splishsplash,
#                                                      out/compare_splishsplash_3d for CASE=dam_break_3d)
# env:   CASE=dam_break | dam_break_3d
#        N=80 (2D: dx = 0.146/N)  DX=0.055 (3D: the spacing; 3,960 water particles, 0.04: 10,500)
#        TEND=0.4 (2D) / 2.0 (3D)  THREADS=2  METHODS="0 4" (0 = WCSPH, 4 = DFSPH, "" = none)
#        SPLASH_VENV=.peers/venv_splash (created on first use; .peers/ is ignored by git)
#        SKIP_SPHLAB=1 to time only the peer; SKIP_BUILD=1 to use ./target/release/sphlab as it is
#        (no cargo build)
#        OMP_WAIT_POLICY=PASSIVE on a busy machine (passed through to SPlisHSPlasH; see below)
#
# Installs pysplishsplash 2.19.0 + numpy into SPLASH_VENV if it is not there (no compilation),
# as ../shared/peers/setup_splishsplash.sh does; runs the peer with bench/splishsplash/run_splash.py
# (2D; a copy of ../shared/peers/run_splash.py, see its header) or bench/splishsplash/run_marin.py
# (3D; written for sphlab on its model: sphlab's water lattice, axes (x, y, z) -> (x, z, y), see its
# docstring). Times reported:
#   process: the whole command, start to exit (both codes: set-up, stepping, output);
#   stepping: SPlisHSPlasH's steps 2..n (what ../shared/notes/peers.md reports: boundary set-up
#             and step 1 excluded, its per-step Python callback included); sphlab's run.json
#             wall_seconds (set-up, stepping, probes, health checks).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
CASE=${CASE:-dam_break}
case "$CASE" in
    dam_break) OUT=${1:-out/compare_splishsplash}; TEND=${TEND:-0.4} ;;
    dam_break_3d) OUT=${1:-out/compare_splishsplash_3d}; TEND=${TEND:-2.0} ;;
    *) echo "error: CASE must be dam_break or dam_break_3d, not '$CASE'" >&2; exit 2 ;;
esac
N=${N:-80}
THREADS=${THREADS:-2}
METHODS=${METHODS-0 4}
V=${SPLASH_VENV:-.peers/venv_splash}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

now() { date +%s.%N; }

preload() {
    local site
    site=$(ls -d "$V"/lib/python3*/site-packages)
    # Importing pysplishsplash segfaults on these machines unless its bundled GL libraries are
    # preloaded (../shared/peers/setup_splishsplash.sh).
    echo "$(ls "$site"/pysplishsplash.libs/libGLdispatch-*.so* | head -1) $(ls "$site"/pysplishsplash.libs/libGLX-*.so* | head -1)"
}

splash_ok() {
    [ -x "$V/bin/python" ] && LD_PRELOAD="$(preload 2>/dev/null)" "$V/bin/python" -c "import pysplishsplash" 2>/dev/null
}

if [ -n "$METHODS" ] && ! splash_ok; then
    echo "installing pysplishsplash 2.19.0 into $V ..." >&2
    rm -rf "$V"
    python3 -m venv "$V"
    "$V/bin/pip" install -q pysplishsplash==2.19.0 numpy
    splash_ok || { echo "error: pysplishsplash installed but does not import" >&2; exit 1; }
fi

# Both codes run $THREADS threads on a machine that may be running other work: OpenMP's barriers
# (SPlisHSPlasH) suffer far more than rayon's when a core is taken (measured here: WCSPH at N = 40
# ran 20x slower on 2 threads than on 1 while another process held a core). Say so up front.
LOAD=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo "?")
echo "load average before: $LOAD (on $(nproc) cores)" >&2
if python3 -c "import sys; sys.exit(0 if float('$LOAD') > 0.5 else 1)" 2>/dev/null; then
    echo "warning: the machine is busy (load $LOAD): timings will be slow; OpenMP's spinning" \
         "barriers slow SPlisHSPlasH most (OMP_WAIT_POLICY=PASSIVE limits that: measured 0.94" \
         "instead of 0.14 M particle-steps/s at N = 40 at load 4.8)" >&2
fi

if [ "$CASE" = dam_break ]; then
    DX=$(python3 -c "print(round(0.146 / $N, 9))")
    echo "dam break, dx = L/$N = $DX m, to t = $TEND s, $THREADS threads; results in $OUT" >&2
else
    DX=${DX:-0.055}
    echo "MARIN dam break 3D, dx = $DX m, to t = $TEND s, $THREADS threads; results in $OUT" >&2
fi

if [ -z "${SKIP_SPHLAB:-}" ]; then
    if [ -z "${SKIP_BUILD:-}" ]; then
        cargo build --release --quiet
    elif [ ! -x ./target/release/sphlab ]; then
        echo "error: SKIP_BUILD is set but ./target/release/sphlab does not exist" >&2
        exit 1
    fi
    echo "sphlab run $CASE --dx $DX --until $TEND --threads $THREADS" >&2
    t0=$(now)
    ./target/release/sphlab run "$CASE" --dx "$DX" --until "$TEND" --threads "$THREADS" \
        --out "$OUT/sphlab"
    t1=$(now)
    python3 -c "print($t1 - $t0)" > "$OUT/sphlab/process_seconds"
fi

for M in $METHODS; do
    name=$([ "$M" = 0 ] && echo wcsph || echo dfsph)
    if [ "$CASE" = dam_break ]; then
        script=bench/splishsplash/run_splash.py; res=(--N "$N"); what="N = $N"
    else
        script=bench/splishsplash/run_marin.py; res=(--dx "$DX"); what="dx = $DX"
    fi
    echo "SPlisHSPlasH method $M ($name), $what, OMP_NUM_THREADS=$THREADS" \
         "OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-(default)}" >&2
    t0=$(now)
    LD_PRELOAD="$(preload)" OMP_NUM_THREADS=$THREADS "$V/bin/python" "$script" \
        --method "$M" "${res[@]}" --tend "$TEND" --out "$OUT/splash_$name" > "$OUT/splash_$name.log" 2>&1 \
        || { echo "error: SPlisHSPlasH $name failed, see $OUT/splash_$name.log" >&2; exit 1; }
    t1=$(now)
    python3 -c "print($t1 - $t0)" > "$OUT/splash_$name/process_seconds"
done

python3 - "$OUT" "$LOAD" "$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo '?')" "$CASE" "$DX" "$TEND" "$THREADS" <<'PY' | tee "$OUT/summary.txt"
import json, os, sys
out = sys.argv[1]
print("%s, dx = %s m, to t = %s s, %s threads" % tuple(sys.argv[4:8]))
print("load average before %s, after %s; OMP_WAIT_POLICY=%s"
      % (sys.argv[2], sys.argv[3], os.environ.get("OMP_WAIT_POLICY", "(default)")))
notes = []
rows = []
def read(p):
    return float(open(p).read())
s = os.path.join(out, "sphlab")
if os.path.exists(os.path.join(s, "run.json")):
    r = json.load(open(os.path.join(s, "run.json")))
    rows.append(("sphlab (WCSPH, f64)", r["fluid_particles"], r["wall_particles"], r["steps"],
                 read(os.path.join(s, "process_seconds")), r["wall_seconds"], r["sim_seconds"]))
for name in ("wcsph", "dfsph"):
    d = os.path.join(out, "splash_" + name)
    if os.path.exists(os.path.join(d, "info.json")):
        i = json.load(open(os.path.join(d, "info.json")))
        rows.append(("SPlisHSPlasH %s (f32)" % name.upper(), i["n_fluid"], i["n_boundary"],
                     i["n_steps"], read(os.path.join(d, "process_seconds")), i["wall_steps_2_to_n"],
                     i["t_end"]))
        if "callback_seconds" in i:   # run_marin.py: the gauges' share of the stepping time
            notes.append("SPlisHSPlasH %s: %.1f s of its stepping is the Python callback (gauges)%s"
                         % (name.upper(), i["callback_seconds"],
                            "; mean DFSPH iterations %.1f (max %d), divergence %.1f"
                            % (i["iters_mean"], i["iters_max"], i["itersV_mean"]) if "iters_mean" in i else ""))
print("%-24s %7s %6s %7s %10s %10s %8s %12s" % ("code", "fluid", "walls", "steps", "process s",
                                            "stepping s", "t end", "Mpart-st/s"))
for name, nf, nw, st, proc, stepping, tend in rows:
    print("%-24s %7d %6d %7d %10.1f %10.1f %8.3f %12.2f" % (name, nf, nw, st, proc, stepping, tend,
                                                        nf * st / stepping / 1e6))
base = [r for r in rows if r[0].startswith("sphlab")]
if base:
    b = base[0]
    for r in rows[1:]:
        # > 1: sphlab is faster. The last ratio is issue 7's: the peer's stepping loop against
        # sphlab's whole command.
        print("%s time / sphlab time: process %.2f, stepping %.2f, %s stepping / sphlab process %.2f"
              % (r[0], r[4] / b[4], r[5] / b[5], r[0].split(" (")[0], r[5] / b[4]))
for n in notes:
    print(n)
PY
