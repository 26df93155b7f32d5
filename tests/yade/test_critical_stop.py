"""The loading ends at the critical state, and only there: a 150-disc run to 40 % strain at a fast
rate, whose checks are replayed on its own history (the stop rule of yade_cases/scene.py:
the criterion of analysis/strength.py over its window and over twice that window, at the guards'
cadence, never before critical_from; here a 5 % window, so that the 150 discs can stop before 40 %)."""
import json

import numpy as np
import pytest

from analysis import runs, strength
from conftest import REPO
from yade_cases import launcher

pytestmark = pytest.mark.yade


def held(h, n, crit):
    x, m, v = h["x"][: n + 1], h["stress_ratio"][: n + 1], strength.volume_column({k: c[: n + 1] for k, c in h.items()}, "biaxial")
    return all(strength.critical_state(x, m, v, "biaxial", **{**crit, "span": k * crit["span"]})["critical_reached"]
               for k in (1, 2))


@pytest.mark.parametrize("stop, ratio_rate, dilatancy", [(1, 0.1, 1.0), (0, 0.1, 1.0), (1, 20.0, 40.0), (0, 20.0, 40.0)])
def test_the_run_stops_exactly_when_the_criterion_first_holds(tmp_path, stop, ratio_rate, dilatancy):
    """With the default thresholds this small, fast sample never settles (it loads to the target);
    with thresholds loose enough to hold at the first check it stops there, unless told not to."""
    table = tmp_path / "crit.table"
    table.write_text("description templates dim n strain snapshots history_every guard_every safety inertial seed "
                     "critical_from stop_at_critical critical_ratio_rate critical_dilatancy_deg critical_span\n"
                     f"crit 'spheres' 2 150 0.4 8 100 5 0.3 1e-2 1 0.1 {stop} {ratio_rate} {dilatancy} 0.05\n")
    res = launcher.run(REPO / "yade_cases" / "biaxial.py", threads=1, timeout=900, cwd=tmp_path,
                       env={"RUNS_ROOT": str(tmp_path / "runs"), "YADE_BATCH": f"{table}:2"})
    assert res.returncode == 0, res.stdout[-2000:]
    run = runs.load(tmp_path / "runs" / "biaxial" / "crit" / "crit")
    h, s = run["history"], run["summary"]
    # the rows at which the scene checked (every guard_every-th row from the first, x >= critical_from)
    checks = [n for n in range(len(h["x"])) if n % 5 == 0 and 0.1 <= h["x"][n] < 0.4]
    crit = strength.criterion_of(run["params"], "biaxial")
    assert crit["ratio_rate"] == ratio_rate
    first = next((n for n in checks if held(h, n, crit)), None)
    if ratio_rate > 1:
        assert stop == 0 or first is not None  # loose enough to hold: the stop branch is exercised
    if stop and first is not None:  # stopped at the first check where it held, with a last snapshot
        assert len(h["x"]) == first + 1 and s["x_end"] < 0.4 and s["critical_reached"]
        snaps = sorted((tmp_path / "runs" / "biaxial" / "crit" / "crit").glob("snap_*.npz"))
        assert json.loads((tmp_path / "runs" / "biaxial" / "crit" / "crit" / "checkpoint.json").read_text())["state_file"] == \
            snaps[-1].name.replace(".npz", ".yade")
    else:  # never held (or not asked to stop): loaded to the target
        assert s["x_end"] == pytest.approx(0.4, abs=0.005)
    assert np.isnan(s["critical_friction_deg"]) != bool(s["critical_reached"])
