"""Convergence study: every numerical knob of the 2D biaxial test against a converged reference,
with its wall time (``scripts/convergence-study [--quick]``; docs/methods.md#12-numerical-quality).

The base case is the biaxial test of the reduced seed-2 table (1.6 MPa, E = 3.2 GPa) on fewer
particles and less strain. Each knob varies one parameter from it, the reference being its most
accurate setting: ``time_step`` (safety factor), ``loading_rate`` (inertial number), ``damping``,
``spheres_per_clump`` (disc clumps of the 49 bundled real grains with N discs each, made here by
``scripts/make-clumps``), ``sample_size`` (particles) and ``precision`` (YADE's double, long double
and float128 builds; on the quick mode's smaller case, float128 being about ten times slower).
Every setting runs with two seeds (sample-to-sample scatter).

The cases are lines of one generated yade-batch table (``$RUNS_ROOT/convergence[_quick]/cases.table``;
run folders ``$RUNS_ROOT/convergence[_quick]/biaxial/cases/<knob>__<setting>__s<seed>``) run by ``scripts/batch`` (double build) and by the launcher with the other builds; finished lines
are skipped, so an interrupted study resumes. The errors and the figure are derived from the run
folders by :mod:`analysis.numerics`.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

from shapes import records
from yade_cases import launcher

BASE = {"templates": "'results/clumps/library_2d/seed2_rhombus.npz'", "dim": 2, "n": 200, "strain": 0.15,
        "sigma3": 1.6e6, "young": 3.2e9, "snapshots": 5, "history_every": 100, "safety": 0.3, "inertial": 1e-3,
        "damping": 0.2}
#: knob -> (parameter, settings, reference); quick mode uses the settings marked by QUICK. Damping
#: is a numerical device with no converged value of its own: its reference is the quasi-static
#: limit, the loading-rate knob's reference (slowest loading at the base damping; REFERENCE_KNOB).
KNOBS = {
    "time_step": ("safety", [0.05, 0.1, 0.2, 0.3, 0.5, 0.8], 0.05),
    "loading_rate": ("inertial", [2e-4, 5e-4, 1e-3, 3e-3, 1e-2], 2e-4),
    "damping": ("damping", [0.02, 0.05, 0.1, 0.2, 0.4, 0.7], None),
    "spheres_per_clump": ("templates", [3, 5, 10, 20], 20),
    "sample_size": ("n", [100, 200, 400, 800], 800),
    "precision": ("build", ["yade-double", "yade-longdouble", "yade-float128"], "yade-float128"),
}
REFERENCE_KNOB = {"damping": "loading_rate"}
QUICK = {"time_step": [0.1, 0.3, 0.8], "loading_rate": [3e-4, 1e-3, 1e-2], "damping": [0.05, 0.2, 0.7],
         "spheres_per_clump": [3, 10], "sample_size": [100, 200], "precision": ["yade-double", "yade-longdouble"]}
#: Quick mode: a smaller, shorter base case (it checks the machinery, not the numbers).
QUICK_BASE = {"n": 100, "strain": 0.06, "snapshots": 3}
QUICK_REFERENCE = {"time_step": 0.1, "loading_rate": 3e-4, "damping": None, "spheres_per_clump": 10,
                   "sample_size": 200, "precision": "yade-longdouble"}


def param_of(knob: str) -> str:
    """The scene parameter a knob sets (:data:`KNOBS`, or a paired-only knob's own name)."""
    return KNOBS[knob][0] if knob in KNOBS else knob


def base_setting(knob: str, quick: bool):
    """The knob's setting in the base case (what the studies use unless a cheaper one is shown to
    be within the tolerance)."""
    if knob not in KNOBS:  # a paired-only knob: the studies run at its reference, the scenes' default
        return PAIRED[knob][1]
    param = param_of(knob)
    if knob == "spheres_per_clump":
        return 10  # results/clumps/library_2d holds 10-disc clumps
    if param == "build":
        return "yade-double"
    return {**BASE, **(QUICK_BASE if quick else {})}[param]


#: Paired mode (``--paired``): the knobs that act on the shearing only, each setting started from
#: the same prepared sample per seed (``prep_safety``, ``prep_damping`` held at the base case's), so
#: that a setting's error is a per-seed difference and sample-to-sample scatter cancels; four seeds;
#: knob -> (settings, reference). The time step is GlobalStiffnessTimeStepper's safety coefficient
#: (1 is its stability limit for a lone contact).
PAIRED = {"time_step": ([0.1, 0.3, 0.5, 0.7, 0.9], 0.1), "loading_rate": ([2e-4, 5e-4, 1e-3, 2e-3], 2e-4),
          "rotational_inertia": ([0.5, 1.0, 2.0], 1.0)}
PAIRED_SEEDS = (1, 2, 3, 4)
#: The time-step series asks only for the peak (docs/methods.md#12-numerical-quality): 8 % strain is
#: well past it (the dense samples peak at 0.5-3 %), at half the cost of the base case's 15 %.
PAIRED_BASE = {"time_step": {"strain": 0.08},
               # the factor on the moments of inertia (the scene's rotational_inertia): seed 2's elongated 2,
               # whose two-sphere clumps turned with half their polar moment until 2026-12-25 (docs/methods.md,
               # section 9.2), at the studies' inertial number, to the peak
               "rotational_inertia": {"templates": "'results/clumps/library_2d/seed2_elongated2.npz'", "strain": 0.05,
                                      "inertial": 2e-4}}

#: Rate mode (``--rate``): the inertial-number series on one prepared sample per (shape, seed), to
#: test the extrapolation of the friction angles to I -> 0 (:mod:`analysis.rate`) against the
#: slowest loading; to 40 % strain, so that the critical state can be reached (the criterion of
#: :mod:`analysis.strength`) and its rate bias measured where it is (10 % strain, the study's first
#: design, left the end window post-peak but not critical: +-5-11 degrees of scatter).
RATE = {"inertial": [1e-4, 2e-4, 5e-4, 1e-3], "shapes": ["circular", "rhombus"], "seeds": (1, 2, 3), "strain": 0.40}


def rate_cases() -> list[dict]:
    """The rate mode's (shape, inertial number, seed) lines."""
    rows = []
    for shape in RATE["shapes"]:
        for value in RATE["inertial"]:
            for seed in RATE["seeds"]:
                line = {**BASE, "templates": f"'results/clumps/library_2d/seed2_{shape}.npz'", "strain": RATE["strain"],
                        "seed": seed, "inertial": value, "prep_safety": BASE["safety"], "prep_damping": BASE["damping"]}
                c = case("loading_rate", value, min(RATE["inertial"]), line, quick=False, paired=True)
                c["description"] = f"{shape}__{value}__s{seed}"
                c["shape"] = shape
                rows.append(c)
    return rows


def paired_cases(knobs=tuple(PAIRED)) -> list[dict]:
    """The paired mode's (knob, setting, seed) lines, for the ``knobs`` asked."""
    rows = []
    for knob, (settings, ref) in ((k, PAIRED[k]) for k in knobs):
        param = param_of(knob)
        for value in settings:
            for seed in PAIRED_SEEDS:
                line = {**BASE, **PAIRED_BASE.get(knob, {}), "seed": seed, param: value, "prep_safety": BASE["safety"],
                        "prep_damping": BASE["damping"]}
                rows.append(case(knob, value, ref, line, quick=False, paired=True)
                            | {"shape": Path(line["templates"].strip("'")).stem.removeprefix("seed2_")})
    return rows


def case(knob: str, value, ref, line: dict, quick: bool, paired: bool) -> dict:
    """One (knob, setting, seed) case: its cases.csv columns and the table line it runs."""
    build = value if param_of(knob) == "build" else "yade-double"
    return {"description": f"{knob}__{value}__s{line['seed']}", "knob": knob, "setting": value, "reference": value == ref,
            "reference_knob": REFERENCE_KNOB.get(knob, knob), "paired": paired,
            "base": value == base_setting(knob, quick), "build": build, "line": line}


def libraries(root: Path, counts) -> dict[int, str]:
    """Disc clumps of the 49 bundled grains with N discs each (made once per N)."""
    out = {}
    for n in counts:
        lib = root / f"library_n{n}"
        if not (lib / "fidelity.csv").is_file():
            subprocess.run([str(launcher.REPO / "scripts" / "make-clumps"),
                            str(launcher.REPO / "shapes/data/stoyan_sand/sand_outlines_long.csv"),
                            "--n-spheres", str(n), "--out", str(lib)], check=True)
        out[n] = f"'{lib}'"
    return out


def cases(quick: bool, root: Path) -> list[dict]:
    """Every (knob, setting, seed) as the table line it runs."""
    seeds = (1, 2)
    rows = []
    for knob, (param, settings, ref) in KNOBS.items():
        settings = QUICK[knob] if quick else settings
        ref = QUICK_REFERENCE[knob] if quick else ref
        libs = libraries(root, settings) if knob == "spheres_per_clump" else {}
        for value in sorted(set(settings) | ({ref} if ref is not None else set()), key=str):
            for seed in seeds:
                small = quick or knob == "precision"  # float128 is about ten times slower: the small case
                line = {**BASE, **(QUICK_BASE if small else {}), "seed": seed}
                if knob == "spheres_per_clump":
                    line["templates"] = libs[value]
                elif param != "build":
                    line[param] = value
                rows.append(case(knob, value, ref, line, quick, paired=False))
    return rows


def write_table(path: Path, rows: list[dict]) -> dict[str, int]:
    """The yade-batch table of all cases; returns description -> line number."""
    cols = ["description", *rows[0]["line"]]
    text = [" ".join(cols)] + [" ".join([r["description"], *(str(r["line"][c]) for c in cols[1:])]) for r in rows]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("# Generated by studies/convergence.py: one line per (knob, setting, seed).\n" + "\n".join(text) + "\n")
    return {r["description"]: k + 3 for k, r in enumerate(rows)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/convergence-study", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer settings on a smaller case (minutes, not an hour)")
    ap.add_argument("--paired", action="store_true", help="time step and loading rate from one prepared sample per "
                                                          "seed, four seeds (-> results/numerics/paired)")
    ap.add_argument("--knobs", default=",".join(PAIRED), help="paired mode: the knobs to run, comma-separated")
    ap.add_argument("--rate", action="store_true", help="the inertial-number series of two shapes and three seeds "
                                                        "from one prepared sample each (-> results/numerics/rate)")
    ap.add_argument("--out", default=None, help="results folder (default results/numerics[/quick, /paired or /rate])")
    a = ap.parse_args(argv)
    if a.quick + a.paired + a.rate > 1:
        ap.error("--quick, --paired and --rate are separate studies: give one")
    runs_root = records.runs_root()
    mode = "quick" if a.quick else "paired" if a.paired else "rate" if a.rate else ""
    name = f"convergence_{mode}" if mode else "convergence"
    root = (runs_root / name).resolve()
    knobs = [k for k in a.knobs.split(",") if k]
    if a.paired and not set(knobs) <= set(PAIRED):
        ap.error(f"--knobs {a.knobs}: the paired mode has {', '.join(PAIRED)}")
    rows = paired_cases(knobs) if a.paired else rate_cases() if a.rate else cases(a.quick, root)
    table = root / "cases.table"
    line_of = write_table(table, rows)
    records.write_csv(root / "cases.csv", [{k: r[k] for k in ("description", "knob", "setting", "reference", "reference_knob", "base", "paired", "build")}
                                           | {"seed": r["line"]["seed"], "shape": r.get("shape", "rhombus")} for r in rows])
    double = [str(line_of[r["description"]]) for r in rows if r["build"] == "yade-double"]
    env = {**os.environ, "RUNS_ROOT": str(root)}
    subprocess.run([str(launcher.REPO / "scripts" / "batch"), str(table), str(launcher.REPO / "yade_cases" / "biaxial.py"),
                    "--lines", ",".join(double)], env=env, check=False, cwd=launcher.REPO)
    for r in rows:
        if r["build"] != "yade-double":
            print(f"[convergence] {r['description']} with {r['build']}", file=sys.stderr, flush=True)
            launcher.run(launcher.REPO / "yade_cases" / "biaxial.py", threads=1, build=r["build"], cwd=launcher.REPO,
                         env={"RUNS_ROOT": str(root), "YADE_BATCH": f"{table}:{line_of[r['description']]}"})
    out = Path(a.out) if a.out else launcher.REPO / "results" / "numerics" / mode
    if a.rate:
        from analysis import rate  # derived from the run folders only
        return rate.main([str(root), "--out", str(out)])
    from analysis import numerics  # derived from the run folders only
    return numerics.main([str(root), "--out", str(out)])


if __name__ == "__main__":
    sys.exit(main())
