# Provenance: written for sphlab, modelled on ../shared/peers/run_splash.py (the 2D Koshizuka &
# Oka driver behind the SPlisHSPlasH rows of ../shared/notes/peers.md, copied here as
# run_splash.py): the same scene-JSON approach, DFSPH/WCSPH settings, step callback and info.json,
# so that bench/compare_splishsplash.sh (CASE=dam_break_3d) runs the peer on sphlab's
# cases/dam_break_3d.toml at the same spacing.
"""MARIN dam break with a box (Kleefsman et al. 2005, SPHERIC Test 2), 3D, with SPlisHSPlasH
(pysplishsplash 2.19.0), headless.

usage: python run_marin.py --dx 0.055 --out DIR [--tend 2.0] [--method {4,0}] [--boundary {0,2}]
                           [--wallgap 0.6|0.7] [--cflmax S] [--obstacle {inset,nominal}]
                           [--roof {closed,open}] [--sampling {0,1}] [--mapcell 0.5]

Axes: sphlab's case is z-up (x along the tank, y across, z up); SPlisHSPlasH is y-up. Every point
is mapped (x, y, z)_sphlab -> (X, Y, Z)_splash = (x, z, y), a mirror (a swap of two axes); the
geometry and the equations are mirror-symmetric, so it changes nothing but the handedness. All
outputs (gauges.csv, snapshots, info.json) are in sphlab's axes.

Geometry (cases/dam_break_3d.toml, cases/data/marin_2005/README.md): tank 3.22 (x) x 1 (y) x 1 (z);
water x 1.992..3.22, the full width, 0.55 m high; box x 0.6635..0.8245, y 0.2985..0.7015,
z 0..0.161; gauges on the vertical lines (x, y) = (2.638, 0.5), (1.488, 0.5), (0.992, 0.5).

Water: sphlab's own lattice, so that both codes start from the same particles. sphlab puts the
centres at ((i+1/2)dx, (j+1/2)dx, (k+1/2)dx) from the tank's corner, keeps those inside the block
and at least dx/2 from every face (src/case/space.rs, build()); at dx = 0.055 that is 22 x 18 x 10
= 3960, at 0.04 30 x 25 x 14 = 10500. A FluidBlock whose corners lie at (k0 - 1/2)dx and
(k1 + 1/2)dx makes SPlisHSPlasH (first particle at start + 2r, round(len/2r) - 1 per axis) generate
exactly that lattice; the count and positions are checked against it and then set exactly (f32).
particleRadius r = dx/2, cubic spline, support 4r = 2dx; particle volume (2r)^3 = dx^3.

Walls (--wallgap, in dx): the boundary surfaces are put GAP = wallgap*dx behind sphlab's solid
faces, i.e. the tank is a closed UnitBox (isWall, mapInvert) spanning [-GAP, 3.22+GAP] x
[-GAP, 1+GAP] x [-GAP, 1+GAP], and the box (--obstacle inset, the default) is the nominal box
shrunk by GAP on its faces (its bottom sunk 2dx under the floor surface), so that in both codes the
fluid sees the solid faces where the first lattice layer, dx/2 from them, is at rest density. The
density of the first layers after step 1 is in info.json (density_floor_layers, ..._ywall0_...):
at dx = 0.055 with Akinci particles wallgap 0.5 / 0.6 / 0.7 give 1064 / 999.8 / 949 kg/m^3 in the
layer next to the floor (interior 999.97), so 0.6 (run_splash.py's 2D value) holds in 3D too; with
volume maps 0.6 / 0.7 / 0.72 give 1132 / 1005 / 986 (map cells half a support radius; at one
support radius 0.7 gives 1011 at the floor but 1065 at the side wall), so --boundary 2 defaults to
0.7. --obstacle nominal puts the box's surface on the nominal faces instead.
Roof (--roof): closed (default) at 1 m + GAP, where sphlab's tank is open above its 1 m walls.
The jet up the x = 0 wall reaches the roof at ~1 s (about a dozen of 3,960 particles above 1 m at
dx = 0.055). --roof open (Akinci only: an open mesh has no volume map) writes a box without its
top face (walls to 1 m, tank_open.obj); there a droplet leaves over the y = 0 wall at ~1 s and
free-falls outside, and its speed then sets the CFL step (415 steps to 2 s instead of 325), so
the timing default is closed.
Boundary handling: --boundary 0 (default) Akinci et al. 2012 particles (--sampling 1, default,
SPlisHSPlasH's regular triangle sampling, deterministic; 0 its Poisson disk sampling, random and
denser), or 2 volume maps (Bender et al. 2019; --mapcell: map cell in support radii, default 0.5,
which costs ~15 s of set-up at dx = 0.055).

Solver: DFSPH (method 4, default) as in run_splash.py: maxError 0.1 %, maxErrorV 0.1 %, min 2
iterations, divergence solver on, CFL method 1 (SPlisHSPlasH's 0.4*2r/vmax) with cflFactor 1,
dt capped at --cflmax (default 0.4 dx / sqrt(2 g 0.55), the CFL step at the front's speed,
6.7 ms at dx = 0.055). --method 0 (WCSPH): Tait gamma 7, c0 = 32.85 m/s, fixed dt = 0.4 dx/c0.
Viscosity: Standard (Monaghan 2005 form, SPlisHSPlasH's factor d = 10 in 3D), kinematic
nu = alpha c0 h / (2(d+2)) = alpha c0 h / 10, the equivalent of sphlab's artificial viscosity
alpha = 0.1 with sphlab's c0 = 10 * max_speed = 10 * 3.285 = 32.85 m/s (~33) and h = 1.2 dx
(sphlab's h_over_dx): nu = 0.0217 m^2/s at dx = 0.055. viscosityBoundary 0, as in run_splash.py
(sphlab's tank walls are no-slip).

Recorded: every step's simulated time, dt, DFSPH iterations and wall clock (step callback);
every 0.01 s of simulated time (sphlab's output_interval) the water height at the three gauges,
measured as sphlab measures it (src/probes/space.rs): the fluid fraction
sum_j V_j W(x - x_j) / max(1 - walls, 0.2) with sphlab's cubic spline at h = 1.2 dx, walls = the
share of the kernel under the floor z = 0 (a half-space of dx-layers), the height being the
highest z on the vertical line, sampled every dx/4, where the fraction is >= 0.5 (NaN where it
never is). gauges.csv: t, h_x2.638, h_x1.488, h_x0.992 (m); gauges_zmax.csv: the simplest
estimate, the highest particle centre within 1.5 dx of the line (+ dx/2). info.json: n_fluid,
n_boundary, n_steps, t_end, wall_steps_2_to_n (steps 2..n, callback included, as run_splash.py),
callback_seconds (the callback's own share of it), wall_total_runSimulation, dt and iteration
statistics, and escape counts (particles outside the tank box or inside the obstacle surface).
"""
import argparse, json, os, sys, time
import numpy as np
import pysplishsplash as sph

ap = argparse.ArgumentParser()
ap.add_argument('--dx', type=float, default=0.055)     # particle spacing = 2 * particleRadius
ap.add_argument('--tend', type=float, default=2.0)
ap.add_argument('--out', required=True)
ap.add_argument('--method', type=int, default=4, choices=[0, 4])   # 4 = DFSPH, 0 = WCSPH
ap.add_argument('--boundary', type=int, default=0, choices=[0, 2])  # 0 Akinci2012, 2 Bender2019
ap.add_argument('--wallgap', type=float, default=None)  # solid surfaces this far (in dx) behind sphlab's faces; default 0.6 (Akinci), 0.7 (volume maps)
ap.add_argument('--obstacle', default='inset', choices=['inset', 'nominal'])
ap.add_argument('--sampling', type=int, default=1, choices=[0, 1])  # Akinci: 0 Poisson disk, 1 regular triangle
ap.add_argument('--cflmax', type=float, default=None)  # default 0.4 dx / sqrt(2 g H)
ap.add_argument('--alpha', type=float, default=0.1)    # AV-equivalent viscosity
ap.add_argument('--sample', type=float, default=0.01)  # gauge sampling interval [s]
ap.add_argument('--roof', default='closed', choices=['open', 'closed'])  # open: Akinci only (see docstring)
ap.add_argument('--mapcell', type=float, default=0.5)  # volume-map cell, in support radii
ap.add_argument('--nozsort', action='store_true')
args = ap.parse_args()

# --- the case, in sphlab's axes (x along, y across, z up) ---
TANK = np.array([3.22, 1.0, 1.0])
WATER = np.array([[1.992, 3.22], [0.0, 1.0], [0.0, 0.55]])
BOX = np.array([[0.6635, 0.8245], [0.2985, 0.7015], [0.0, 0.161]])
GAUGES = [('h_x2.638', 2.638, 0.5), ('h_x1.488', 1.488, 0.5), ('h_x0.992', 0.992, 0.5)]
g, rho0, H = 9.81, 1000.0, 0.55
dx = args.dx
r = dx / 2
vmax_ref = np.sqrt(2 * g * H)                # sphlab's max_speed 3.285 m/s
c0 = 10.0 * vmax_ref                         # sphlab's c0, 32.85 m/s
gamma = 7.0
B = rho0 * c0 ** 2 / gamma
h_sphlab = 1.2 * dx                          # sphlab's smoothing length (h_over_dx)
nu = args.alpha * c0 * h_sphlab / 10.0       # 3D: 2(d+2) = 10
dt_wc = 0.4 * dx / c0
cflmax = args.cflmax if args.cflmax is not None else 0.4 * dx / vmax_ref
if args.wallgap is None:
    args.wallgap = 0.6 if args.boundary == 0 else 0.7
GAP = args.wallgap * dx
assert not (args.roof == 'open' and args.boundary == 2), 'volume maps need a closed mesh: --roof closed'
os.makedirs(args.out, exist_ok=True)

def to_splash(p):
    """sphlab (x, y, z) -> SPlisHSPlasH (x, z, y); works on (..., 3) arrays; its own inverse."""
    p = np.asarray(p, dtype=float)
    return p[..., [0, 2, 1]]

# --- sphlab's water lattice (src/case/space.rs build(): centres (k+1/2)dx, in the block, >= dx/2 from faces) ---
def first(v):
    return int(np.ceil(v / dx - 0.5 - 1e-9))

def lattice_range(a):
    ks = [k for k in range(first(WATER[a, 0]), first(WATER[a, 1]))
          if (k + 0.5) * dx >= 0.5 * dx * (1 - 1e-9) and TANK[a] - (k + 0.5) * dx >= 0.5 * dx * (1 - 1e-9)]
    return ks[0], ks[-1] + 1          # contiguous: the clearance only trims the ends

KR = [lattice_range(a) for a in range(3)]
NL = [k1 - k0 for k0, k1 in KR]
n_lattice = int(np.prod(NL))
# FluidBlock corners (sphlab axes) giving exactly that lattice
blk_lo = np.array([(k0 - 0.5) * dx for k0, _ in KR])
blk_hi = np.array([(k1 + 0.5) * dx for _, k1 in KR])

# --- boundaries (in sphlab axes first) ---
models = os.path.join(os.path.dirname(sys.executable), 'data/models/UnitBox.obj')
tank_lo = np.array([-GAP, -GAP, -GAP])
tank_hi = TANK + GAP
if args.roof == 'open':
    tank_hi[2] = TANK[2]                     # sphlab: side walls 1 m high, no roof
if args.obstacle == 'inset':
    box_lo = BOX[:, 0] + GAP
    box_hi = BOX[:, 1] - GAP
else:
    box_lo = BOX[:, 0].copy()
    box_hi = BOX[:, 1].copy()
box_lo[2] = -GAP - 2 * dx                    # sunk under the floor surface: no slit at its foot
support = 2 * dx                              # SPlisHSPlasH's support radius 4r

def mapres(size):
    return [int(max(4, round(s / (args.mapcell * support)))) for s in size]

def open_box_obj(lo, hi, path):
    """An axis-aligned box without its top face (sphlab axes in, SPlisHSPlasH axes written):
    floor and four side walls, two triangles each, wound to face inwards."""
    V = [[(lo, hi)[i >> 0 & 1][0], (lo, hi)[i >> 1 & 1][1], (lo, hi)[i >> 2 & 1][2]] for i in range(8)]
    # vertex index = bx + 2 by + 4 bz (b = 0: lo, 1: hi); quads as (a, b, c, d)
    quads = [(0, 2, 3, 1),            # floor z = lo
             (0, 1, 5, 4), (2, 6, 7, 3),   # y = lo, y = hi
             (0, 4, 6, 2), (1, 3, 7, 5)]   # x = lo, x = hi
    with open(path, 'w') as f:
        f.write('# open-top tank for run_marin.py (SPlisHSPlasH axes: X = x, Y = z up, Z = y)\n')
        for v in V:
            f.write('v %.9g %.9g %.9g\n' % tuple(to_splash(v)))
        for a, b, c, d in quads:
            f.write('f %d %d %d\nf %d %d %d\n' % (a + 1, b + 1, c + 1, a + 1, c + 1, d + 1))
    return path

def rigid(lo, hi, wall):
    if wall and args.roof == 'open':
        obj = open_box_obj(lo, hi, os.path.join(os.path.abspath(args.out), 'tank_open.obj'))
        return {"geometryFile": obj, "translation": [0, 0, 0], "scale": [1, 1, 1],
                "rotationAxis": [1, 0, 0], "rotationAngle": 0, "isDynamic": False, "isWall": True,
                "mapInvert": True, "mapThickness": 0.0, "mapResolution": [4, 4, 4],
                "samplingMode": args.sampling}
    c, s = to_splash((lo + hi) / 2), to_splash(hi - lo)
    return {"geometryFile": models, "translation": c.tolist(), "scale": s.tolist(),
            "rotationAxis": [1, 0, 0], "rotationAngle": 0, "isDynamic": False, "isWall": wall,
            "mapInvert": wall, "mapThickness": 0.0, "mapResolution": mapres(s),
            "samplingMode": args.sampling}

ZSORT = not args.nozsort
conf = {"pause": False, "sim2D": False, "particleRadius": r, "simulationMethod": args.method,
        "gravitation": [0, -g, 0], "boundaryHandlingMethod": args.boundary, "enableZSort": ZSORT,
        "numberOfStepsPerRenderUpdate": 1,
        "WCSPH": {"stiffness": B, "exponent": gamma},
        "DFSPH": {"minIterations": 2, "maxIterations": 100, "maxError": 0.1,
                  "maxIterationsV": 100, "maxErrorV": 0.1, "enableDivergenceSolver": True}}
if args.method == 0:
    # SPlisHSPlasH's CFL only looks at particle velocity, not at c0 -> fixed acoustic step
    conf.update({"cflMethod": 0, "timeStepSize": dt_wc})
else:
    conf.update({"cflMethod": 1, "cflFactor": 1.0, "cflMaxTimeStepSize": cflmax,
                 "timeStepSize": min(0.001, cflmax)})
bl, bh = to_splash(blk_lo), to_splash(blk_hi)
scene = {
    "Configuration": conf,
    "Materials": [{"id": "Fluid", "density0": rho0, "viscosityMethod": 1, "vorticityMethod": 0,
                   "Standard viscosity": {"viscosity": nu, "viscosityBoundary": 0.0}}],
    "RigidBodies": [rigid(tank_lo, tank_hi, True), rigid(box_lo, box_hi, False)],
    "FluidBlocks": [{"denseMode": 0, "start": np.minimum(bl, bh).tolist(), "end": np.maximum(bl, bh).tolist(),
                     "translation": [0, 0, 0], "scale": [1, 1, 1]}],
}
scene_file = os.path.join(args.out, 'scene.json')
json.dump(scene, open(scene_file, 'w'), indent=1)

base = sph.Exec.SimulatorBase()
base.init(sceneFile=scene_file, useGui=False, initialPause=False, stopAt=args.tend,
          useCache=False, outputDir=args.out)
base.initSimulation()
sim = sph.Simulation.getCurrent()
fm = sim.getFluidModel(0)
n = fm.numActiveParticles()
assert n == n_lattice, ('FluidBlock gave %d particles, sphlab lattice %d' % (n, n_lattice))
I, J, K = np.meshgrid(*[np.arange(k0, k1) for k0, k1 in KR], indexing='ij')
X0 = (np.stack([I.ravel(), J.ravel(), K.ravel()], 1) + 0.5) * dx          # sphlab axes
Pb = to_splash(np.asarray(fm.getFieldBuffer('position')).reshape(-1, 3)[:n].astype(float))
# the block's own lattice is sphlab's (as sets of points; order differs)
key = lambda P: np.lexsort(np.round(P / dx - 0.5).T)
block_max_dev = float(np.abs(Pb[key(Pb)] - X0[key(X0)]).max())
assert block_max_dev < 1e-4 * max(1.0, dx / 0.01), block_max_dev
XS = to_splash(X0).astype(np.float32)
for i in range(n):
    fm.setPosition(i, XS[i])
    fm.setPosition0(i, XS[i])

ts = sim.getTimeStep()
info = dict(code='SPlisHSPlasH 2.19.0 (pysplishsplash)', case='MARIN dam break (SPHERIC Test 2), 3D',
            method={0: 'WCSPH', 4: 'DFSPH'}[args.method], dx=dx, particle_radius=r,
            support_radius=sim.getSupportRadius(), axes='splash (X,Y,Z) = sphlab (x,z,y); outputs in sphlab axes',
            n_fluid=n, lattice=NL, block_max_dev=block_max_dev, c0=c0, stiffness=B, nu=nu,
            dt_fixed=dt_wc if args.method == 0 else None, cfl_max=cflmax if args.method == 4 else None,
            kernel=sim.getValueInt(sim.KERNEL_METHOD), grad_kernel=sim.getValueInt(sim.GRAD_KERNEL_METHOD),
            cfl_method=sim.getValueInt(sim.CFL_METHOD), boundary_method=args.boundary,
            sampling_mode=args.sampling if args.boundary == 0 else None,
            wall_gap=GAP, wallgap_dx=args.wallgap, obstacle=args.obstacle, roof=args.roof,
            tank_box=[tank_lo.tolist(), tank_hi.tolist()], obstacle_box=[box_lo.tolist(), box_hi.tolist()],
            volume0=fm.getVolume(0), mass0=fm.getMass(0), omp_threads=os.environ.get('OMP_NUM_THREADS'))
try:
    vb = fm.getViscosityBase()
    info['viscosity_read_back'] = vb.getValueFloat(sph.Viscosity_Standard.VISCOSITY_COEFFICIENT)
except Exception as e:
    info['viscosity_read_back'] = repr(e)
print(json.dumps(info), flush=True)

# --- gauges, measured as sphlab does ---
hs = h_sphlab
sig = 1.0 / (np.pi * hs ** 3)

def W(q):
    return sig * np.where(q < 1, 1 - 1.5 * q ** 2 + 0.75 * q ** 3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))

ZG = np.linspace(0.0, TANK[2], int(np.ceil(TANK[2] / (0.25 * dx))) + 1)   # sphlab: step dx/4
# the floor's share: dx-thick layers at z = -(k+1/2)dx, each a plane of volume density dx per area:
# A(s) = 2 pi int_|s|^2h W(r) r dr
rr = np.linspace(0, 2 * hs, 4001)
Wr = W(rr / hs) * rr
cumA = 2 * np.pi * (np.trapezoid(Wr, rr) - np.concatenate([[0], np.cumsum((Wr[1:] + Wr[:-1]) / 2 * np.diff(rr))]))
A = lambda s: np.interp(np.abs(s), rr, cumA, right=0.0)
WALLS = sum(dx * A(ZG + (k + 0.5) * dx) for k in range(int(np.ceil(2 * hs / dx)) + 1))

def gauge_heights(P, vol):
    out, zmx = [], []
    for _, gx, gy in GAUGES:
        d2 = (P[:, 0] - gx) ** 2 + (P[:, 1] - gy) ** 2
        m = d2 < (2 * hs) ** 2
        pz, v, dd = P[m, 2], vol[m], d2[m]
        R = np.sqrt(dd[None, :] + (ZG[:, None] - pz[None, :]) ** 2)
        frac = (W(R / hs) * v[None, :]).sum(1) / np.maximum(1 - WALLS, 0.2)
        wet = np.nonzero(frac >= 0.5)[0]
        if len(wet) == 0:
            h = np.nan
        elif wet[-1] == len(ZG) - 1:
            h = ZG[-1]
        else:
            k = wet[-1]
            c, a = frac[k], frac[k + 1]
            h = ZG[k] + (c - 0.5) / (c - a) * (ZG[k + 1] - ZG[k])
        out.append(h)
        near = dd < (1.5 * dx) ** 2
        zmx.append(float(pz[near].max() + 0.5 * dx) if near.any() else np.nan)
    return out, zmx

def escapes(P):
    tol = 1e-3 * dx
    hi = tank_hi.copy()
    if args.roof == 'open':
        hi[2] = np.inf                       # above the walls is not out (it may fall back in)
    outside = np.any((P < tank_lo - tol) | (P > hi + tol), axis=1)
    inside_box = np.all((P > box_lo + tol) & (P < box_hi - tol), axis=1)
    return int(outside.sum()), int(inside_box.sum()), int(np.isnan(P).any(axis=1).sum())

tm = sph.TimeManager.getCurrent()
mass = fm.getMass(0)
rec_t, rec_dt, rec_wall, rec_it, rec_itv = [], [], [], [], []
gauge_rows, zmax_rows = [], []
snaps = {}
SNAP_T = [0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0]
st = dict(cnt=0, next_sample=0.0, cb_s=0.0, max_out=0, max_in_box=0, max_nan=0, snap=0, zmax=0.0)

def sample(t):
    P = to_splash(np.asarray(fm.getFieldBuffer('position')).reshape(-1, 3)[:n].astype(float))
    rho = np.asarray(fm.getFieldBuffer('density'))[:n].astype(float)
    vol = mass / np.maximum(rho, 1e-6)
    hg, zm = gauge_heights(P, vol)
    gauge_rows.append([t] + hg)
    zmax_rows.append([t] + zm)
    o, b, nn = escapes(P)
    st['zmax'] = max(st['zmax'], float(np.nanmax(P[:, 2])))
    st['max_out'], st['max_in_box'], st['max_nan'] = max(st['max_out'], o), max(st['max_in_box'], b), max(st['max_nan'], nn)
    while st['snap'] < len(SNAP_T) and t >= SNAP_T[st['snap']] - 1e-9:
        snaps['t%.3f' % t] = P.astype(np.float32)
        st['snap'] += 1
    return P, rho

def cb():
    c0_ = time.perf_counter()
    st['cnt'] += 1
    t = tm.getTime()
    rec_t.append(t)
    rec_dt.append(tm.getTimeStepSize())
    if args.method == 4:
        rec_it.append(ts.getValueInt(sph.TimeStepDFSPH.SOLVER_ITERATIONS))
        rec_itv.append(ts.getValueInt(sph.TimeStepDFSPH.SOLVER_ITERATIONS_V))
    if st['cnt'] == 1:
        P, rho = sample(t)
        info['density_after_step1'] = [float(rho.min()), float(rho.mean()), float(rho.max())]
        # density by layer from the floor (x 2.3..2.9, y 0.3..0.7, away from every wall), and
        # from the x = 3.22 wall and the y = 0 wall at mid height
        mid = (np.abs(P[:, 0] - 2.6) < 0.3) & (np.abs(P[:, 1] - 0.5) < 0.2)
        kz = np.round(P[:, 2] / dx - 0.5).astype(int)
        info['density_floor_layers'] = [float(rho[mid & (kz == k)].mean()) for k in range(4)]
        midh = (np.abs(P[:, 2] - 0.27) < 0.1) & (np.abs(P[:, 1] - 0.5) < 0.2)
        kx = np.round(P[:, 0] / dx - 0.5).astype(int)
        info['density_xwall_layers'] = [float(rho[midh & (kx == kk)].mean()) for kk in range(kx.max(), kx.max() - 4, -1)]
        midy = (np.abs(P[:, 2] - 0.27) < 0.1) & (np.abs(P[:, 0] - 2.6) < 0.3)
        ky = np.round(P[:, 1] / dx - 0.5).astype(int)
        info['density_ywall0_layers'] = [float(rho[midy & (ky == k)].mean()) for k in range(4)]
        info['density_interior'] = float(rho[mid & (kz >= 3) & (kz <= NL[2] - 4)].mean())
        info['density_top_layer'] = float(rho[mid & (kz == KR[2][1] - 1)].mean())
        st['next_sample'] = args.sample
    elif t >= st['next_sample'] - 1e-9:
        sample(t)
        while st['next_sample'] <= t + 1e-9:
            st['next_sample'] += args.sample
    c1_ = time.perf_counter()
    st['cb_s'] += c1_ - c0_ if st['cnt'] > 1 else 0.0
    rec_wall.append(c1_)

base.setTimeStepCB(cb)
t0 = time.perf_counter()
base.runSimulation()
t1 = time.perf_counter()
if gauge_rows[-1][0] < tm.getTime() - 1e-9:
    P, _ = sample(tm.getTime())      # the end state (not timed)
else:
    P = to_splash(np.asarray(fm.getFieldBuffer('position')).reshape(-1, 3)[:n].astype(float))
nb = 0
if args.boundary == 0:
    for k in range(sim.numberOfBoundaryModels()):
        nb += sim.getBoundaryModel(k).numberOfParticles()
rw = np.array(rec_wall)
o, b, nn = escapes(P)
info.update(variant=('vmap' if args.boundary == 2 else 'akinci'),
            boundary={2: 'volume maps (Bender2019)', 0: 'Akinci2012 particles, %s sampling'
                      % ('regular triangle' if args.sampling == 1 else 'Poisson disk')}[args.boundary],
            threads=int(os.environ.get('OMP_NUM_THREADS', '0')),
            wall_what='steps 2..n incl. python callback (boundary init and step 1 excluded)',
            dt_rule=('fixed dt=0.4*dx/c0=%.3g s' % dt_wc) if args.method == 0 else 'CFL dt=0.4*dx/vmax, max %.3g s' % cflmax,
            viscosity='Standard (Monaghan05 form) nu=%.4g m2/s = alpha*c0*1.2dx/10, alpha=%g, c0=%.2f' % (nu, args.alpha, c0),
            notes='WCSPH stiffness=%.0f gamma=7' % B if args.method == 0 else 'DFSPH maxError 0.1%%, maxErrorV 0.1%%, min 2 iters')
info.update(n_boundary=nb, n_steps=st['cnt'] - 1, n_steps_total=st['cnt'], t_end=rec_t[-1],
            wall_total_runSimulation=t1 - t0,
            # time from the end of step 1 to the end of the last step (excludes boundary setup in step 1)
            wall_steps_2_to_n=rw[-1] - rw[0], callback_seconds=st['cb_s'],
            dt_min=float(np.min(rec_dt)), dt_max=float(np.max(rec_dt)), dt_mean=float(np.mean(rec_dt)),
            escaped_end=o, inside_obstacle_end=b, nan_end=nn,
            escaped_max=st['max_out'], inside_obstacle_max=st['max_in_box'], nan_max=st['max_nan'],
            z_highest_sampled=st['zmax'])
if args.method == 4:
    it, itv = np.array(rec_it), np.array(rec_itv)
    info.update(iters_mean=float(it.mean()), iters_max=int(it.max()), iters_at_max=int((it >= 100).sum()),
                itersV_mean=float(itv.mean()), itersV_max=int(itv.max()), itersV_at_max=int((itv >= 100).sum()))
hdr = 't,' + ','.join(gn for gn, _, _ in GAUGES)
np.savetxt(os.path.join(args.out, 'gauges.csv'), np.array(gauge_rows), delimiter=',', header=hdr, comments='', fmt='%.6g')
np.savetxt(os.path.join(args.out, 'gauges_zmax.csv'), np.array(zmax_rows), delimiter=',', header=hdr, comments='', fmt='%.6g')
np.savez(os.path.join(args.out, 'steps.npz'), t=np.array(rec_t), dt=np.array(rec_dt), wall=rw,
         iters=np.array(rec_it), itersV=np.array(rec_itv))
np.savez_compressed(os.path.join(args.out, 'snapshots.npz'), **snaps)
json.dump(info, open(os.path.join(args.out, 'info.json'), 'w'), indent=1)
print(json.dumps(info), flush=True)
base.cleanup()
