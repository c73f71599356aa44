# YADE 2023.02a oedometer recorder for grainlab's concealed diagnose cases (bench/diagnose/make_cases.py).
# usage: yade -n -j1 -x yade_oedometer.py SCAN0.csv OUT_DIR PARAMS.json
# PARAMS.json: {"radius": m, "height": m, "young": Pa, "mu": grain friction, "mu_wall": side-wall friction,
#               "rate": 1/s, "final_strain": -, "samples": n, "scan_strains": [..], "damping": local,
#               optional "law": "linear" (FrictPhys, default) | "hertz" (MindlinPhys), "poisson": 0.3}
# Writes OUT_DIR/load.csv (axial_strain, axial_displacement, top_force, bottom_force, axial_stress) and
# OUT_DIR/scan_NNN.csv (id,x,y,z,radius,qw,qx,qy,qz). Compression positive.
import sys, json, math
from yade import utils, geom
from yade import *  # noqa

scan0, out, pfile = sys.argv[1], sys.argv[2], sys.argv[3]
P = json.load(open(pfile))
R, H, E = P["radius"], P["height"], P["young"]
HERTZ = P.get("law", "linear") == "hertz"  # Hertz–Mindlin (MindlinPhys: G = E / (2 (1 + nu))) instead of linear FrictPhys
NU = P.get("poisson", 0.3)
grain = O.materials.append(FrictMat(young=E, poisson=NU, frictionAngle=math.atan(P["mu"]), density=2650.0))
# interaction friction = min of the two materials' angles: side wall gets mu_wall, platens 0
side = O.materials.append(FrictMat(young=E, poisson=NU, frictionAngle=math.atan(P["mu_wall"]), density=2650.0))
plat = O.materials.append(FrictMat(young=E, poisson=NU, frictionAngle=0.0, density=2650.0))
O.bodies.append(geom.facetCylinder(center=(0, 0, 0.5 * H), radius=R, height=1.3 * H, segmentsNumber=48, wallMask=4,
                                   material=side))
bottom = O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=plat))
top = O.bodies.append(utils.wall(H, axis=2, sense=-1, material=plat))
rows = [l.split(',') for l in open(scan0).read().split('\n')[1:] if l.strip()]
ids = {}
for r in rows:
    b = O.bodies.append(utils.sphere((float(r[1]), float(r[2]), float(r[3])), float(r[4]), material=grain))
    ids[b] = int(float(r[0]))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb(), Bo1_Wall_Aabb()], verletDist=0.05 * R / 10),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys()] if HERTZ else [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_MindlinPhys_Mindlin()] if HERTZ else [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=P.get("damping", 0.4), gravity=(0, 0, 0)),
]
O.dt = 0.3 * PWaveTimeStep()
v = P["rate"] * H
O.bodies[top].state.vel = Vector3(0, 0, -v)
area = math.pi * R * R
n = P["samples"]
targets = [P["final_strain"] * (i + 1) / n for i in range(n)]
scans = sorted(P["scan_strains"])
load = open(out + "/load.csv", "w")
load.write("axial_strain,axial_displacement,top_force,bottom_force,axial_stress\n")
q0 = {b.id: b.state.ori for b in O.bodies if b.id in ids}


def write_scan(k, strain):
    f = open(out + "/scan_%03d.csv" % k, "w")
    f.write("id,x,y,z,radius,qw,qx,qy,qz\n")
    for b in O.bodies:
        if b.id not in ids:
            continue
        p = b.state.pos
        q = b.state.ori * q0[b.id].conjugate()
        axis, ang = q.toAxisAngle()
        s = math.sin(0.5 * ang)
        f.write("%d,%.9e,%.9e,%.9e,%.9e,%.9f,%.9f,%.9f,%.9f\n" % (ids[b.id], p[0], p[1], p[2], b.shape.radius,
                                                              math.cos(0.5 * ang), axis[0] * s, axis[1] * s, axis[2] * s))
    f.close()


write_scan(0, 0.0)
actual = []
k = 1
window = 50
for e in targets:
    dz = e * H
    steps = int(round((dz - (H - O.bodies[top].state.pos[2])) / (v * O.dt)))
    if steps > window:
        O.run(steps - window, True)
    ft = fb = 0.0
    m = 0
    for i in range(window):  # average the platen forces over the last steps before the sample
        O.run(1, True)
        ft += O.forces.f(top)[2]
        fb += -O.forces.f(bottom)[2]
        m += 1
    strain = (H - O.bodies[top].state.pos[2]) / H
    ft, fb = ft / m, fb / m
    load.write("%.9e,%.9e,%.9e,%.9e,%.9e\n" % (strain, strain * H, ft, fb, ft / area))
    while k <= len(scans) and strain >= scans[k - 1] - 0.25 * P["final_strain"] / n:
        write_scan(k, strain)
        actual.append(strain)
        k += 1
load.close()
json.dump({"scan_strains_actual": actual, "steps": O.iter, "dt": O.dt}, open(out + "/yade_run.json", "w"))
