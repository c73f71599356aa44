# YADE side of the grainlab comparison: the bundle's grains in a rigid box, the top wall driven down at
# rate * H0; records the top-wall force and writes axial_strain,axial_stress at the bundle's load.csv
# strains (mean over +-100 steps, as grainlab does).
# usage: yade -n -j1 -x yade_oedometer.py BUNDLE_DIR OUT_CSV DT
import sys, json, math, time
from yade import utils
from yade import *  # noqa
bundle, outcsv, dt = sys.argv[1], sys.argv[2], float(sys.argv[3])
man = json.load(open(bundle + "/experiment.json"))
lo, hi = man["specimen"]["min"], man["specimen"]["max"]
rate = man["loading"]["axial_strain_rate"]
targets = [float(l) for l in open(bundle + "/load.csv").read().split("\n")[1:] if l.strip()]
E, ratio, mu, damping = 1e8, 0.4, 0.5, 0.3
grain = O.materials.append(FrictMat(young=E, poisson=ratio, frictionAngle=math.atan(mu), density=2650.0))
wallm = O.materials.append(FrictMat(young=E, poisson=ratio, frictionAngle=0.0, density=2650.0))
for (pos, ax, sense) in ((lo[0], 0, 1), (hi[0], 0, -1), (lo[1], 1, 1), (hi[1], 1, -1), (lo[2], 2, 1)):
    O.bodies.append(utils.wall(pos, axis=ax, sense=sense, material=wallm))
top = O.bodies.append(utils.wall(hi[2], axis=2, sense=-1, material=wallm))
rows = [l.split(',') for l in open(bundle + "/scan_000.csv").read().split('\n')[1:] if l.strip()]
for r in rows:
    O.bodies.append(utils.sphere((float(r[1]), float(r[2]), float(r[3])), float(r[4]), material=grain))
H0 = hi[2] - lo[2]
area = (hi[0] - lo[0]) * (hi[1] - lo[1])
v = rate * H0
O.bodies[top].state.vel = (0, 0, -v)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], verletDist=0.2 * 0.30e-3),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=damping, gravity=(0, 0, 0)),
]
O.dt = dt
# step index of each target strain; window = +-100 steps bounded by half the distance to neighbours
stepOf = [t * H0 / (v * dt) for t in targets]
half = [100] * len(targets)
for k in range(len(targets)):
    gaps = [abs(stepOf[k] - stepOf[j]) / 2 for j in (k - 1, k + 1) if 0 <= j < len(targets)]
    half[k] = int(min([100] + [g for g in gaps]))
nsteps = int(math.ceil(stepOf[-1] + half[-1])) + 1
forces = []
t0 = time.time()
chunk = 1
# record every step: O.run(1) per step is slow in Python, so run in chunks and read the force once per
# step through a PyRunner
O.engines = O.engines + [PyRunner(command='forces.append(O.forces.f(%d)[2])' % top, iterPeriod=1)]
O.run(nsteps, True)
wall = time.time() - t0
with open(outcsv, "w") as f:
    f.write("axial_strain,axial_stress,top_force\n")
    for k, t in enumerate(targets):
        c = int(round(stepOf[k]))
        w = forces[max(0, c - half[k]): c + half[k] + 1]
        fz = sum(w) / len(w)
        f.write("%.6f,%.8e,%.8e\n" % (t, fz / area, fz))
print("YADE oedometer: %d grains, %d steps of %.3g s, %.1f s wall, final top force %.4g N"
      % (len(rows), nsteps, dt, wall, forces[-1]))
