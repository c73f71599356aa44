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

# One row per case: tag (for --select), engine, test, effect or None, its parameters, loading rate (None:
# --rate). strength_size_effect: bonded-agglomerate specimens with fracture (AGGLOMERATE_CASES below).
# gravity at g = 9.81 on this 4 mm specimen is ~70 Pa of weight against kPa–MPa platen stresses (below
# any noise), so it is generated at 9.81 (expected: undetectable, reported as such) and at 50 m/s².
# viscous_damping needs a loading rate at which the dashpot stress is visible: 20 /s.
CASES = [
    ("ctrl_g1", "grainlab", "oedometer", None, {}, None),
    ("ctrl_g2", "grainlab", "oedometer", None, {}, None),
    ("wf_g_lo", "grainlab", "oedometer", "wall_friction", {"mu_wall": 0.1}, None),
    ("wf_g_hi", "grainlab", "oedometer", "wall_friction", {"mu_wall": 0.3}, None),
    ("rr_g_lo", "grainlab", "oedometer", "rolling_resistance", {"mu_roll": 0.2}, None),
    ("rr_g_hi", "grainlab", "oedometer", "rolling_resistance", {"mu_roll": 0.5}, None),
    ("hz_g_lo", "grainlab", "oedometer", "hertz_contact", {"shear_modulus": 3.0e8}, None),
    ("hz_g_hi", "grainlab", "oedometer", "hertz_contact", {"shear_modulus": 3.0e9}, None),
    ("vd_g_lo", "grainlab", "oedometer", "viscous_damping", {"beta": 0.3}, 20.0),
    ("vd_g_hi", "grainlab", "oedometer", "viscous_damping", {"beta": 0.9}, 20.0),
    ("gr_g_lo", "grainlab", "oedometer", "gravity", {"g": 9.81}, None),
    ("gr_g_hi", "grainlab", "oedometer", "gravity", {"g": 50.0}, None),
    ("ctrl_gt", "grainlab", "triaxial", None, {}, None),
    ("pf_gt", "grainlab", "triaxial", "platen_friction", {"mu_platen": 0.4}, None),
    ("rr_gt", "grainlab", "triaxial", "rolling_resistance", {"mu_roll": 0.3}, None),
    ("ctrl_y", "yade", "oedometer", None, {"mu_wall": 0.0}, None),
    ("wf_y_lo", "yade", "oedometer", "wall_friction", {"mu_wall": 0.15}, None),
    ("wf_y_hi", "yade", "oedometer", "wall_friction", {"mu_wall": 0.35}, None),
    ("hz_y", "yade", "oedometer", "hertz_contact", {"shear_modulus": 1.0e8}, None),
]
# strength_size_effect (session 4): bonded agglomerate specimens that crush. Each P1 grain becomes an hcp
# agglomerate of sub-spheres (r_sub = 0.1 mm, ~20–50 spheres per grain, ~6,000 spheres, parallel bonds
# whose mean strength is chosen so that bonds break within the 8 % strain range: contact force ~ axial
# stress × d², 1 MPa × (0.7 mm)² ≈ 0.5 N over a bond area π r_sub² ≈ 3e-8 m² ≈ 16 MPa). P1's grains span
# d = 0.60–0.84 mm around d_ref = 0.7 mm, so the Weibull size effect σ(d) = σ̄ (d/d_ref)^(−3/m) spreads the
# bond strengths by (0.86–1.2)^(−3/m): ±35 % at m = 2, ±10 % at m = 5 (the two magnitudes). The control
# has the same agglomerates without the size effect. These cases carry a user model (OUT/models/ID.toml:
# the agglomerate specimen and bond parameters as the user knows them from single-grain tests, no effect),
# which run_bench.py passes to `diagnose --model`. Expensive: one grainlab run of ~6,000 bonded spheres is
# minutes, so they are made only on request (`--select agg`, tags in AGGLOMERATE_CASES).
AGGLOMERATE_CASES = ["ctrl_ga", "ss_g_lo", "ss_g_hi"]
CASES += [
    ("ctrl_ga", "grainlab", "oedometer", None, {}, None),
    ("ss_g_lo", "grainlab", "oedometer", "strength_size_effect", {"weibull_m": 5.0, "d_ref": 0.7e-3}, None),
    ("ss_g_hi", "grainlab", "oedometer", "strength_size_effect", {"weibull_m": 2.0, "d_ref": 0.7e-3}, None),
]
AGGLOMERATE_SECTIONS = (
    "[specimen]\ngrains = \"agglomerates\"\ntemplate = \"hcp\"\nsub_radius = 1.0e-4\n"
    "[bond]\nradius_multiplier = 1.0\ntensile_strength_mean = 1.6e7\ntensile_strength_sd = 3.0e6\n"
    "shear_strength_mean = 1.6e7\nshear_strength_sd = 3.0e6\n"
    "[time]\ndensity_scaling = 100.0\n")

# hertz_contact on an unload–reload path (session 5): the monotonic cases above cannot separate the laws
# (fabric stiffening of the loose packing hides the ε^{3/2} shape, docs/diagnose.md "Known limits"); with
# the fabric nearly frozen on unloading the unloading modulus scales as σ_rev^{1/3} (Hertz) vs σ_rev^0
# (linear). Path (`loop_path`): 0.1 % rows to 3 %, unload 0.15 % and reload in 0.025 % rows, on to 7.5 %,
# the same loop again, on to 8 % (stress ratio of the two reversals ≈ 10; a first trial with 0.5 %-deep
# loops at 2 % and 5 % unloaded the specimen completely within 0.1–0.3 %). Scans at their first crossing.
# The linear control has the same path. `--select loop`.
LOOP_CASES = ["ctrl_g_loop", "hz_g_loop"]
CASES += [
    ("ctrl_g_loop", "grainlab", "oedometer", None, {}, None),
    ("hz_g_loop", "grainlab", "oedometer", "hertz_contact", {"shear_modulus": 3.0e8}, None),
]
# the 300-grain timing case (session 6, issue 7's "300-grain oedometer diagnosed in <= 15 minutes"): wall
# friction 0.2 on a taller specimen, made with `--select big --grains 300` (P1's packing stacked in z, see
# stacked_scan0). Appended last, so that every older id stays the same. `--select big`.
BIG_CASES = ["wf_g_big"]
CASES += [
    ("wf_g_big", "grainlab", "oedometer", "wall_friction", {"mu_wall": 0.2}, None),
]


def stacked_scan0(src, n, H, dst):
    """A specimen of n grains from P1's scan_000 (200 grains, heights 0..H): the packing repeated in z with
    period H (each copy touches the plane z = kH from above, the one below from below, so copies do not
    overlap), the n lowest grains kept; returns the new height max(z + r). Grains keep their radii and the
    mould radius; ids are renumbered 0..n-1."""
    lines = open(src).read().strip().splitlines()
    head, rows = lines[0], [l.split(",") for l in lines[1:]]
    cols = head.split(",")
    iz, ir = cols.index("z"), cols.index("radius")
    grains = []
    k = 0
    while len(grains) < n + len(rows):
        for r in rows:
            g = list(r)
            g[iz] = "%.9e" % (float(r[iz]) + k * H)
            grains.append(g)
        k += 1
    grains.sort(key=lambda g: float(g[iz]))
    grains = grains[:n]
    with open(dst, "w") as f:
        f.write(head + "\n")
        for i, g in enumerate(grains):
            g[0] = str(i)
            f.write(",".join(g) + "\n")
    return max(float(g[iz]) + float(g[ir]) for g in grains)


def loop_path(final, step=1e-3, loop_step=2.5e-4, reversals=((0.03, 0.0015), (0.075, 0.0015))):
    """Axial strains in row order: monotonic to each reversal strain, back by its depth and up again in
    loop_step rows, on to the next."""
    out, e = [], 0.0
    for top, depth in list(reversals) + [(final, 0.0)]:
        while e + step <= top + 1e-12:
            e = round(e + step, 9)
            out.append(e)
        if depth > 0:
            while e - loop_step >= top - depth - 1e-12:
                e = round(e - loop_step, 9)
                out.append(e)
            while e + loop_step <= top + 1e-12:
                e = round(e + loop_step, 9)
                out.append(e)
    return out


# the bench of 2026-12-12 07:40 (8 cases); `--select legacy`
LEGACY = ["ctrl_g1", "ctrl_g2", "wf_g_lo", "wf_g_hi", "rr_g_lo", "hz_g_lo", "ctrl_y", "wf_y_lo"]


def manifest(height, radius, rate, strains, scan_strains, desc, test="oedometer", confining=None):
    m = {
        "format": "grainlab-experiment/1", "test": test, "description": desc,
        "specimen": {"shape": "cylinder", "radius": radius, "height": height, "bottom_z": 0.0},
        "grain_material": {"density": 2650.0},
        "loading": {"moving_platen": "top", "axial_strain_rate": rate},
        "curves": "load.csv",
        "scans": [{"file": "scan_%03d.csv" % k, "axial_strain": e} for k, e in enumerate([0.0] + scan_strains)],
    }
    if test == "triaxial":
        m["specimen"]["confining_stress"] = confining
        m["specimen"]["lateral_boundary"] = "rigid_servo"
    return m


def model_toml(effect, params, kn, mu, agglomerates=False):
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
    if agglomerates:
        t += AGGLOMERATE_SECTIONS
    return t


def user_model_toml():
    """What the user of an agglomerate case believes: the specimen and bond parameters, no effect."""
    return 'format = "grainlab-model/1"\n' + AGGLOMERATE_SECTIONS


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grainlab", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--only", choices=["g", "y"], default=None, help="engine filter: g = grainlab, y = YADE")
    ap.add_argument("--select", default=None, help="comma list of case tags (see CASES), or 'legacy'")
    ap.add_argument("--skip", default=None, help="comma list of case tags not to make")
    ap.add_argument("--rate", type=float, default=2.0)
    ap.add_argument("--samples", type=int, default=80)
    ap.add_argument("--final-strain", type=float, default=0.08)
    ap.add_argument("--confining", type=float, default=2.0e5, help="triaxial confining stress (Pa)")
    ap.add_argument("--scan0", default=P1 + "/scan_000.csv")
    ap.add_argument("--grains", type=int, default=0,
                    help="grains of the specimen (0: the scan0 as is; N: P1's packing stacked in z, the N lowest grains)")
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
    if a.grains > 0:
        scan0 = work + "/scan0_%d_grains.csv" % a.grains
        H = stacked_scan0(a.scan0, a.grains, H, scan0)
        a.scan0 = scan0
    sel = None
    if a.select:
        sel = (set(LEGACY) if a.select == "legacy" else set(AGGLOMERATE_CASES) if a.select == "agg"
               else set(LOOP_CASES) if a.select == "loop" else set(BIG_CASES) if a.select == "big"
               else set(a.select.split(",")))
    skip = set(a.skip.split(",")) if a.skip else set()
    # the agglomerate and loop cases come after, so that the 19 older ids (and the agglomerate ones) stay the same
    base = len(CASES) - len(AGGLOMERATE_CASES) - len(LOOP_CASES) - len(BIG_CASES)
    order = list(range(base))
    rng.shuffle(order)
    order += list(range(base, len(CASES)))
    for n, ci in enumerate(order):
        tag, engine, test, effect, params, rate = CASES[ci]
        rate = rate or a.rate
        # the random draws happen for every case so that a case's id and parameters do not depend on the selection
        cid = "case_%02d_%04x" % (n + 1, rng.randrange(1 << 16))
        mu = round(rng.uniform(0.3, 0.6), 3)
        kn = round(10 ** rng.uniform(4.5, 5.5), -2)
        young = round(10 ** rng.uniform(7.8, 8.5), -5)
        if (a.only and engine[0] != a.only) or (sel is not None and tag not in sel) or tag in skip:
            continue
        if sel is None and (tag in AGGLOMERATE_CASES or tag in LOOP_CASES or tag in BIG_CASES):  # expensive / new: only when selected
            continue
        path = loop_path(a.final_strain) if tag in LOOP_CASES else strains
        agg = tag in AGGLOMERATE_CASES
        bdir = a.out + "/bundles/" + cid
        shutil.rmtree(bdir, ignore_errors=True)
        os.makedirs(bdir)
        t0 = time.time()
        conf = a.confining if test == "triaxial" else None
        if engine == "grainlab":
            tdir = work + "/" + cid + "_template"
            shutil.rmtree(tdir, ignore_errors=True)
            os.makedirs(tdir)
            m = manifest(H, R, rate, path, scan_strains, "template", test, conf)
            json.dump(m, open(tdir + "/experiment.json", "w"), indent=1)
            open(tdir + "/load.csv", "w").write("axial_strain\n" + "".join("%.9e\n" % e for e in path))
            for k in range(len(scan_strains) + 1):
                shutil.copy(a.scan0, tdir + "/scan_%03d.csv" % k)
            open(work + "/" + cid + ".toml", "w").write(model_toml(effect, params, kn, mu, agg))
            if agg:
                os.makedirs(a.out + "/models", exist_ok=True)
                open(a.out + "/models/" + cid + ".toml", "w").write(user_model_toml())
            sdir = work + "/" + cid + "_sim"
            r = subprocess.run([a.grainlab, "-q", "simulate", "--from-experiment", tdir, "--model", work + "/" + cid + ".toml",
                                "--out", sdir, "--no-vtk", "--no-hdf5", "--threads", "1"], capture_output=True, text=True, timeout=1800)
            if r.returncode != 0:
                print("FAILED", cid, tag, r.stderr.strip()[-400:], file=sys.stderr)
                shutil.rmtree(bdir)
                continue
            shutil.copy(sdir + "/load.csv", bdir + "/load.csv")
            for k in range(len(scan_strains) + 1):
                shutil.copy(sdir + "/scan_%03d.csv" % k if k else a.scan0, bdir + "/scan_%03d.csv" % k)
            actual = scan_strains
            truth_model = {"engine": "grainlab DEM", "test": test, "normal_stiffness": kn if effect != "hertz_contact" else None,
                           "friction": mu}
        else:
            if test != "oedometer":
                raise SystemExit("the YADE recorder makes oedometer tests only")
            pj = work + "/" + cid + "_yade.json"
            yp = {"radius": R, "height": H, "young": young, "mu": mu, "mu_wall": params.get("mu_wall", 0.0), "rate": rate,
                  "final_strain": a.final_strain, "samples": a.samples, "scan_strains": scan_strains, "damping": 0.4}
            if effect == "hertz_contact":  # Hertz–Mindlin (YADE MindlinPhys): E from G and nu
                yp["law"] = "hertz"
                yp["poisson"] = 0.2
                yp["young"] = 2 * params["shear_modulus"] * (1 + 0.2)
            json.dump(yp, open(pj, "w"))
            r = subprocess.run(["yade", "-n", "-j1", "-x", HERE + "/yade_oedometer.py", a.scan0, bdir, pj], capture_output=True,
                               text=True, timeout=1800)
            if r.returncode != 0 or not os.path.exists(bdir + "/load.csv"):
                print("FAILED", cid, tag, (r.stdout + r.stderr).strip()[-400:], file=sys.stderr)
                shutil.rmtree(bdir)
                continue
            actual = json.load(open(bdir + "/yade_run.json"))["scan_strains_actual"]
            os.remove(bdir + "/yade_run.json")
            truth_model = {"engine": "YADE 2023.02a", "test": test, "contact_modulus": yp["young"], "friction": mu,
                           "law": yp.get("law", "linear (FrictPhys)")}
        m = manifest(H, R, rate, strains, actual,
                     "oedometric compression of a dry granular specimen in a rigid mould" if test == "oedometer"
                     else "drained triaxial compression of a dry granular specimen", test, conf)
        m["scans"] = m["scans"][: len(actual) + 1]
        json.dump(m, open(bdir + "/experiment.json", "w"), indent=1)
        truth = {"case": cid, "tag": tag, "missing_physics": ([{"name": effect, "parameters": params}] if effect else []),
                 "model": truth_model, "generation_seconds": round(time.time() - t0, 1)}
        json.dump(truth, open(a.out + "/truth/" + cid + ".json", "w"), indent=1)
        print("made", cid, tag, "in %.0f s" % (time.time() - t0), flush=True)


if __name__ == "__main__":
    main()
