#!/usr/bin/env python3
"""Concealed-data generator for `grainlab diagnose` (issue 7).

Makes oedometer recordings with hidden physics, by two independent engines:
  * grainlab's own DEM:  `grainlab simulate --from-experiment TEMPLATE --model HIDDEN.toml`
  * YADE 2023.02a:       `yade -n -j1 -x yade_oedometer.py` (bench/diagnose/yade_oedometer.py)
The specimen is the public P1 bundle's scan_000 (200 grains, mould R = 2.16 mm) unless --scan0 is given.

Each case gets a random opaque id; its bundle goes to OUT/bundles/<id>/ and the answer to
OUT/truth/<id>.json, a folder the diagnosis never reads (the runner scores against it afterwards).

usage: make_cases.py --grainlab PATH/grainlab --out OUT [--seed N] [--only g|y] [--rate 2.0]
"""
import argparse, json, os, random, shutil, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
P1 = "/work/shared/experiments/P1_wall_friction_public"

# (engine, effect or None, parameters, extra model keys)
CASES = [
    ("grainlab", None, {}, {}),
    ("grainlab", None, {}, {}),
    ("grainlab", "wall_friction", {"mu_wall": 0.1}, {}),
    ("grainlab", "wall_friction", {"mu_wall": 0.3}, {}),
    ("grainlab", "rolling_resistance", {"mu_roll": 0.2}, {}),
    ("grainlab", "hertz_contact", {"shear_modulus": 3.0e8}, {}),
    ("yade", None, {"mu_wall": 0.0}, {}),
    ("yade", "wall_friction", {"mu_wall": 0.15}, {}),
]


def manifest(height, radius, rate, strains, scan_strains, desc):
    return {
        "format": "grainlab-experiment/1", "test": "oedometer", "description": desc,
        "specimen": {"shape": "cylinder", "radius": radius, "height": height, "bottom_z": 0.0},
        "grain_material": {"density": 2650.0},
        "loading": {"moving_platen": "top", "axial_strain_rate": rate},
        "curves": "load.csv",
        "scans": [{"file": "scan_%03d.csv" % k, "axial_strain": e} for k, e in enumerate([0.0] + scan_strains)],
    }


def model_toml(effect, params, kn, mu):
    law = "hertz" if effect == "hertz_contact" else "linear"
    t = 'format = "grainlab-model/1"\n[contact]\nlaw = "%s"\nfriction = %g\n' % (law, mu)
    if law == "hertz":
        t += "shear_modulus = %g\npoisson = 0.2\n" % params["shear_modulus"]
    else:
        t += "normal_stiffness = %g\n" % kn
    t += "[damping]\nlocal = 0.7\n"
    if effect and effect != "hertz_contact":
        t += "[effects.%s]\nenabled = true\n" % effect
        for k, v in params.items():
            t += "%s = %g\n" % (k, v)
    return t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grainlab", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--only", choices=["g", "y"], default=None)
    ap.add_argument("--rate", type=float, default=2.0)
    ap.add_argument("--samples", type=int, default=80)
    ap.add_argument("--final-strain", type=float, default=0.08)
    ap.add_argument("--scan0", default=P1 + "/scan_000.csv")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    p1 = json.load(open(P1 + "/experiment.json"))
    H, R = p1["specimen"]["height"], p1["specimen"]["radius"]
    strains = [a.final_strain * (i + 1) / a.samples for i in range(a.samples)]
    scan_strains = [0.02, 0.04, 0.06, 0.08]
    os.makedirs(a.out + "/bundles", exist_ok=True)
    os.makedirs(a.out + "/truth", exist_ok=True)
    work = a.out + "/work"
    os.makedirs(work, exist_ok=True)
    order = list(range(len(CASES)))
    rng.shuffle(order)
    for n, ci in enumerate(order):
        engine, effect, params, _ = CASES[ci]
        if a.only and engine[0] != a.only:
            continue
        cid = "case_%02d_%04x" % (n + 1, rng.randrange(1 << 16))
        bdir = a.out + "/bundles/" + cid
        shutil.rmtree(bdir, ignore_errors=True)
        os.makedirs(bdir)
        mu = round(rng.uniform(0.3, 0.6), 3)
        kn = round(10 ** rng.uniform(4.5, 5.5), -2)
        t0 = time.time()
        if engine == "grainlab":
            tdir = work + "/" + cid + "_template"
            shutil.rmtree(tdir, ignore_errors=True)
            os.makedirs(tdir)
            m = manifest(H, R, a.rate, strains, scan_strains, "template")
            json.dump(m, open(tdir + "/experiment.json", "w"), indent=1)
            open(tdir + "/load.csv", "w").write("axial_strain\n" + "".join("%.9e\n" % e for e in strains))
            for k in range(len(scan_strains) + 1):
                shutil.copy(a.scan0, tdir + "/scan_%03d.csv" % k)
            open(work + "/" + cid + ".toml", "w").write(model_toml(effect, params, kn, mu))
            sdir = work + "/" + cid + "_sim"
            r = subprocess.run([a.grainlab, "-q", "simulate", "--from-experiment", tdir, "--model", work + "/" + cid + ".toml",
                                "--out", sdir, "--no-vtk", "--no-hdf5", "--threads", "1"], capture_output=True, text=True, timeout=1800)
            if r.returncode != 0:
                print("FAILED", cid, r.stderr.strip()[-400:], file=sys.stderr)
                shutil.rmtree(bdir)
                continue
            shutil.copy(sdir + "/load.csv", bdir + "/load.csv")
            for k in range(len(scan_strains) + 1):
                shutil.copy(sdir + "/scan_%03d.csv" % k if k else a.scan0, bdir + "/scan_%03d.csv" % k)
            actual = scan_strains
            truth_model = {"engine": "grainlab DEM", "normal_stiffness": kn if effect != "hertz_contact" else None, "friction": mu}
        else:
            pj = work + "/" + cid + "_yade.json"
            young = round(10 ** rng.uniform(7.8, 8.5), -5)
            json.dump({"radius": R, "height": H, "young": young, "mu": mu, "mu_wall": params.get("mu_wall", 0.0), "rate": a.rate,
                       "final_strain": a.final_strain, "samples": a.samples, "scan_strains": scan_strains, "damping": 0.4},
                      open(pj, "w"))
            r = subprocess.run(["yade", "-n", "-j1", "-x", HERE + "/yade_oedometer.py", a.scan0, bdir, pj], capture_output=True,
                               text=True, timeout=1800)
            if r.returncode != 0 or not os.path.exists(bdir + "/load.csv"):
                print("FAILED", cid, (r.stdout + r.stderr).strip()[-400:], file=sys.stderr)
                shutil.rmtree(bdir)
                continue
            actual = json.load(open(bdir + "/yade_run.json"))["scan_strains_actual"]
            os.remove(bdir + "/yade_run.json")
            truth_model = {"engine": "YADE 2023.02a", "contact_modulus": young, "friction": mu}
        m = manifest(H, R, a.rate, strains, actual, "oedometric compression of a dry granular specimen in a rigid mould")
        m["scans"] = m["scans"][: len(actual) + 1]
        json.dump(m, open(bdir + "/experiment.json", "w"), indent=1)
        truth = {"case": cid, "missing_physics": ([{"name": effect, "parameters": params}] if effect else []),
                 "model": truth_model, "generation_seconds": round(time.time() - t0, 1)}
        json.dump(truth, open(a.out + "/truth/" + cid + ".json", "w"), indent=1)
        print("made", cid, "in %.0f s" % (time.time() - t0), flush=True)


if __name__ == "__main__":
    main()
