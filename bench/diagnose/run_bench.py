#!/usr/bin/env python3
"""Runs `grainlab diagnose` on every concealed case made by make_cases.py (and on the public P1
bundle) and scores the answer against the truth files, which only this scorer reads.

usage: run_bench.py --grainlab PATH/grainlab --cases CASES_DIR --out OUT_DIR [--forward column|dem]
                    [--budget-minutes 15] [--results bench/RESULTS.md]
Per case: named effects vs truth, fitted parameter error, misfit before/after on the affected
observables (those with a located mismatch), runtime. Writes OUT_DIR/bench.json and the markdown
table into the '## diagnose' section of RESULTS (other sections untouched).
"""
import argparse, json, os, re, subprocess, time

P1 = "/work/shared/experiments/P1_wall_friction_public"


def score(diag, truth):
    named = sorted(m["name"] for m in diag["missing_physics"])
    want = sorted(m["name"] for m in truth["missing_physics"])
    perr = []
    for t in truth["missing_physics"]:
        for m in diag["missing_physics"]:
            if m["name"] == t["name"]:
                for k, v in t["parameters"].items():
                    if k in m["parameters"] and v:
                        perr.append("%s %.3g vs %.3g (%+.0f %%)" % (k, m["parameters"][k], v, 100 * (m["parameters"][k] / v - 1)))
    aff = sorted({m["observable"] for m in diag["mismatches"]})
    b = diag["baseline"]["misfit"]["per_observable"]
    f = diag["final"]["misfit"]["per_observable"]
    before = sum(b.get(o, 0) for o in aff)
    after = sum(f.get(o, 0) for o in aff)
    return {"named": named, "truth": want, "correct": named == want, "parameter_error": perr, "affected": aff,
            "misfit_before": before, "misfit_after": after, "reduction": (before / after) if after > 0 else None,
            "total_before": diag["baseline"]["misfit"]["total"], "total_after": diag["final"]["misfit"]["total"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grainlab", required=True)
    ap.add_argument("--cases", required=True, nargs="+", help="one or more folders made by make_cases.py")
    ap.add_argument("--ids", default=None, help="comma list of case ids to run (default: all)")
    ap.add_argument("--threads", default="0")
    ap.add_argument("--out", required=True)
    ap.add_argument("--forward", default="column")
    ap.add_argument("--budget-minutes", default="15")
    ap.add_argument("--results", default=None)
    ap.add_argument("--no-p1", action="store_true")
    ap.add_argument("--extra", default="", help="further diagnose options, one string (e.g. '--dem-ratio-floor ratio')")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    jobs = []
    if not a.no_p1 and os.path.exists(P1):
        jobs.append(("P1_wall_friction_public", P1, {"missing_physics": [{"name": "wall_friction", "parameters": {"mu_wall": 0.2}}],
                                                     "model": {"engine": "YADE 2023.02a (public, README)"}}))
    ids = set(a.ids.split(",")) if a.ids else None
    caseDir = {}
    for cdir in a.cases:
        bdir = os.path.join(cdir, "bundles")
        for cid in sorted(os.listdir(bdir)) if os.path.isdir(bdir) else []:
            if ids is not None and cid not in ids:
                continue
            caseDir[cid] = cdir
            jobs.append((cid, os.path.join(bdir, cid), None))
    rows = []
    for cid, bundle, truth in jobs:
        out = os.path.join(a.out, cid)
        t0 = time.time()
        cmd = [a.grainlab, "-q", "diagnose", bundle, "--out", out, "--forward", a.forward, "--budget-minutes", a.budget_minutes,
               "--threads", a.threads, "--no-plots"] + a.extra.split()
        umodel = os.path.join(caseDir.get(cid, ""), "models", cid + ".toml")  # the user's model (agglomerate cases)
        if cid in caseDir and os.path.exists(umodel):
            cmd += ["--model", umodel]
        r = subprocess.run(cmd, capture_output=True, text=True)
        dt = time.time() - t0
        if truth is None:  # read the answer only after the diagnosis finished
            truth = json.load(open(os.path.join(caseDir[cid], "truth", cid + ".json")))
        if r.returncode != 0:
            rows.append({"case": cid, "error": r.stderr.strip()[-300:], "runtime_s": dt, "engine": truth["model"]["engine"]})
            continue
        diag = json.load(open(os.path.join(out, "diagnosis.json")))
        s = score(diag, truth)
        s.update({"case": cid, "runtime_s": dt, "engine": truth["model"]["engine"], "simulator": diag["simulator"],
                  "test": diag.get("test", ""), "tag": truth.get("tag", "")})
        rows.append(s)
        print(cid, s["named"], "truth", s["truth"], "ok" if s["correct"] else "WRONG", "%.0f s" % dt, flush=True)
    json.dump(rows, open(os.path.join(a.out, "bench.json"), "w"), indent=1)
    md = ["", "Forward model `--forward %s`, budget %s min; machine: 2 shared cores (load from other engineers)." % (a.forward, a.budget_minutes), "",
          "| case | engine | truth | named | ok | parameter (fit vs truth) | misfit on affected obs. before → after | runtime |",
          "|---|---|---|---|---|---|---|---|"]
    for s in rows:
        if "error" in s:
            md.append("| %s | %s | | error: %s | no | | | %.0f s |" % (s["case"], s["engine"], s["error"].replace("|", "/")[:120], s["runtime_s"]))
            continue
        red = ("%.3g → %.3g (%.1f×)" % (s["misfit_before"], s["misfit_after"], s["reduction"])) if s["reduction"] else "%.3g" % s["misfit_before"]
        md.append("| %s | %s | %s | %s | %s | %s | %s | %.0f s |" % (s["case"], s["engine"] + (" " + s["test"] if s.get("test") else ""),
                                                                 ", ".join(s["truth"]) or "[]",
                                                                 ", ".join(s["named"]) or "[]", "yes" if s["correct"] else "**no**",
                                                                 "; ".join(s["parameter_error"]) or "—", red, s["runtime_s"]))
    ok = sum(1 for s in rows if s.get("correct"))
    md.append("")
    md.append("%d / %d cases named exactly the concealed effects (controls: []) ." % (ok, len(rows)))
    text = "\n".join(md) + "\n"
    open(os.path.join(a.out, "bench.md"), "w").write(text)
    print(text)
    if a.results:
        head = "## diagnose (issue 7): concealed-data benchmark"
        body = head + "\n" + "Generated by `bench/diagnose/make_cases.py`, scored by `bench/diagnose/run_bench.py`.\n" + text
        old = open(a.results).read() if os.path.exists(a.results) else "# Benchmark results\n"
        sec = re.compile(r"^## diagnose \(issue 7\).*?(?=^## |\Z)", re.S | re.M)
        new = sec.sub(body + "\n", old) if sec.search(old) else old.rstrip("\n") + "\n\n" + body
        open(a.results, "w").write(new)


if __name__ == "__main__":
    main()
