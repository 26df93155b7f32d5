"""Stability suite: stiff and extreme cases of the 2D biaxial test (``scripts/stability-check [--quick]``).

Each case is one line of a generated yade-batch table (``$RUNS_ROOT/stability[_quick]/cases.table``),
a small biaxial test (100 particles, 1 % axial strain at 1.6 MPa) with one parameter pushed:
contact stiffness over decades at fixed stress, an aspect ratio of 0.2 (a line of six discs),
clumps with very small members (r_min = 0.02 r_eq), a 10 MPa confining stress, near-rigid walls
(1000 x stiffer), a time step 10 x the estimate and a loading 500 x too fast. Every case must either
finish stable (the guards of :func:`yade_cases.scene.guard` never crossed, the energy balance
closed within :data:`yade_cases.guards.LIMITS`), be refused up front by a stated limit
(:func:`yade_cases.scene.refuse`), or stop early with a message naming the limit crossed.
Writes ``results/numerics[/quick]/stability.csv``: case, what it pushes, expected and actual
outcome, the message, and the figures behind it.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from analysis import numerics
from shapes import records
from shapes.characterize2d import discs
from shapes.clumps import library
from yade_cases import launcher

BASE = {"templates": "'spheres'", "dim": 2, "n": 100, "strain": 0.01, "sigma3": 1.6e6, "young": 3.2e9, "snapshots": 2,
        "history_every": 100, "safety": 0.3, "inertial": 1e-3, "wall_stiffness": 1.0, "prep_max_iterations": 400_000,
        "max_steps": 5_000_000}


def line_template(root: Path) -> str:
    """A clump of six discs in a line, aspect ratio 0.2 (library format)."""
    c = np.column_stack([np.arange(6) * 1.6, np.zeros(6)])
    r = np.ones(6)
    mass = discs.mass_properties(c, r)
    mass.update(volume=mass["area"], method="disc-union-exact")
    library.save(root, "line_ar0.2", c, r, mass, records.sha256_text("line of six discs"), "constructed", {}, dim=2)
    return f"'{root / 'line_ar0.2.npz'}'"


def tiny_members(root: Path) -> str:
    """Disc clumps of the bundled grains with 20 members down to 0.02 r_eq."""
    lib = root / "tiny_members"
    if not (lib / "fidelity.csv").is_file():
        subprocess.run([str(launcher.REPO / "scripts" / "make-clumps"),
                        str(launcher.REPO / "shapes/data/stoyan_sand/sand_outlines_long.csv"), "--n-spheres", "20",
                        "--r-min", "0.02", "--out", str(lib)], check=True)
    return f"'{lib}'"


def cases(root: Path, quick: bool) -> list[dict]:
    """(name, what it pushes, expected outcome, the line's overrides)."""
    out = [("stiffness_E_over_sigma_10", "contact stiffness E = 10 sigma_3", "refused", {"young": 1.6e7}),
           ("stiffness_E_over_sigma_1e2", "contact stiffness E = 100 sigma_3 (accepted; overlaps near 1 %)", "stopped",
            {"young": 1.6e8}),
           ("stiffness_E_over_sigma_1e3", "contact stiffness E = 1000 sigma_3", "stable", {"young": 1.6e9}),
           ("stiffness_E_over_sigma_2e3", "contact stiffness E = 2000 sigma_3 (the seed-2 study)", "stable", {}),
           ("stiffness_E_over_sigma_1e4", "contact stiffness E = 10^4 sigma_3", "stable", {"young": 1.6e10}),
           ("stiffness_E_over_sigma_1e5", "contact stiffness E = 10^5 sigma_3 (a step 10 x shorter; the loading reaches the elastic "
            "strain sigma / E before a wave crosses the sample, and a lateral wall lets go)", "stopped",
            {"young": 1.6e11}),
           ("aspect_ratio_0.2", "clumps of six discs in a line", "stable", {"templates": line_template(root)}),
           ("tiny_members", "clumps with members down to 0.02 r_eq", "stable", {"templates": tiny_members(root)}),
           ("tiny_members_small_budget", "the same, with a budget of 1000 steps", "refused",
            {"templates": tiny_members(root), "max_steps": 1000}),
           ("confining_10MPa", "sigma_3 = 10 MPa at the studies' E", "stable", {"sigma3": 1e7}),
           ("near_rigid_walls", "walls 1000 x stiffer than the grains", "stable", {"wall_stiffness": 1000.0}),
           ("time_step_10x", "time-step safety 3 (GlobalStiffnessTimeStepper; above 1 is unstable by construction)",
            "refused", {"safety": 3.0, "prep_max_iterations": 50_000}),
           ("loading_500x", "inertial number 0.5", "stopped", {"inertial": 0.5})]
    if quick:
        keep = {"stiffness_E_over_sigma_10", "stiffness_E_over_sigma_1e4", "stiffness_E_over_sigma_1e5", "aspect_ratio_0.2", "tiny_members",
                "tiny_members_small_budget",  # tiny_members: where a time-step cap too high shows (scene.rotation_cap)
                "near_rigid_walls", "loading_500x"}
        out = [c for c in out if c[0] in keep]
    return out


def outcome(folder: Path, returncode: int, stderr: str = "") -> dict:
    s = json.loads((folder / "summary.json").read_text()) if (folder / "summary.json").is_file() else {}
    if returncode == 2 and not s:  # a parameter refused before any work (yade_cases/params.py)
        s = {"status": "refused: " + (stderr.strip().splitlines() or ["bad parameter"])[-1]}
    status = s.get("status", f"no summary (exit status {returncode})")
    kind = "stable" if status == "done" else "refused" if status.startswith("refused") else "stopped"
    return {"outcome": kind, "message": status, "exit_status": returncode,
            **{k: s.get(k) for k in ("peak_friction_deg", "mean_overlap_over_d50", "max_overlap_over_d50",
                                     "energy_balance_error", "kinetic_energy_ratio_max", "dt", "steps")}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/stability-check", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    root = (records.runs_root() / ("stability_quick" if a.quick else "stability")).resolve()
    rows = cases(root, a.quick)
    cols = ["description", *BASE]
    text = [" ".join(cols)] + [" ".join([name, *(str({**BASE, **over}[c]) for c in cols[1:])]) for name, _, _, over in rows]
    table = root / "cases.table"
    table.parent.mkdir(parents=True, exist_ok=True)
    table.write_text("# Generated by studies/stability.py\n" + "\n".join(text) + "\n")
    out_rows = []
    for k, (name, what, expected, _) in enumerate(rows):
        folder = numerics.cases_folder(root) / name
        res = launcher.run(launcher.REPO / "yade_cases" / "biaxial.py", threads=1, cwd=launcher.REPO, timeout=3600,
                           env={"RUNS_ROOT": str(root), "YADE_BATCH": f"{table}:{k + 3}"})
        got = outcome(folder, res.returncode, res.stderr)
        out_rows.append({"case": name, "pushes": what, "expected": expected, **got})
        print(f"[stability] {name}: {got['outcome']} (expected {expected}): {got['message'][:120]}", file=sys.stderr, flush=True)
    out = Path(a.out) if a.out else launcher.REPO / "results" / "numerics" / ("quick" if a.quick else "")
    records.write_csv(out / "stability.csv", out_rows)
    records.write_json(out / "stability_provenance.json", records.provenance([table], {"base": BASE, "quick": a.quick}))
    return 0 if all(r["outcome"] == r["expected"] for r in out_rows) else 1


if __name__ == "__main__":
    sys.exit(main())
