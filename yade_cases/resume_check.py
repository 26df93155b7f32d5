"""A resumed walled run's servo against the uninterrupted one, step by step.

Run: ``yade -n -x -j1 yade_cases/resume_check.py OUT.json RUN_FOLDER``, on the finished run
folder of a walled biaxial test (its last snapshot state and the walls of ``checkpoint.json``).
Loads the state, runs 37 steps (to an iteration the controller's stiffness update does not fall
on) and saves it, as a signal's checkpoint does; runs 25 steps on (the uninterrupted forces);
then reloads the saved state twice and runs the same 25 steps, once as loaded and once with
:func:`yade_cases.scene.resume_step`. ``OUT.json``: the largest relative difference of any
stress-controlled wall's force from the uninterrupted one, ``raw`` and ``resumed``.
"""
import json
import sys
from pathlib import Path

import numpy as np
from yade import O
from yade.wrapper import TriaxialStressController

from shapes import records
from yade_cases import runfolder, scene

out, run = sys.argv[1], Path(sys.argv[2])
ck = json.loads((run / "checkpoint.json").read_text())
walls = sorted(i for pair in ck["state"]["sample"]["walls"].values() for i in pair)
STEPS = 25


def forces(n: int, first=None) -> np.ndarray:
    """The walls' force magnitudes (N) after each of ``n`` steps, shape (n, walls); ``first``
    runs the first step instead of a plain step."""
    rows = []
    for k in range(n):
        (first if k == 0 and first else lambda: O.run(1, True))()
        rows.append([np.linalg.norm(np.array(O.forces.f(i))) for i in walls])
    return np.array(rows)


O.load(str(run / ck["state_file"]))
O.run(37, True)
saved = runfolder.save_state(Path(out).with_suffix(".yade"))
held = forces(STEPS)
loaded = held > 0.05 * held.max()  # the walls that carry the sample (2D: not the two dummy walls)
errors = {}
for name, first in (("raw", None), ("resumed", lambda: scene.resume_step(scene.find(TriaxialStressController)))):
    O.load(str(saved))
    errors[name] = float(np.max(np.abs(forces(STEPS, first)[loaded] / held[loaded] - 1)))
records.write_json(out, {**errors, "iter": O.iter, "walls": int(loaded.any(axis=0).sum())})
