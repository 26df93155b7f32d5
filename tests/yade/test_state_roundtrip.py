"""A saved YADE state reloads exactly: same snapshot, and the same continuation; a stop leaves
the scene between two whole steps."""
import numpy as np
import pytest

from analysis import snapshot

pytestmark = pytest.mark.yade


def test_save_reload_and_export_round_trip_exactly(run_yade, tmp_path):
    res = run_yade("yade_cases/state_roundtrip.py", tmp_path)
    assert res["iter"] == 10
    for first, second in (("before", "after"), ("continued_original", "continued_reloaded")):
        a, b = snapshot.load(tmp_path / f"{first}.npz"), snapshot.load(tmp_path / f"{second}.npz")
        assert set(a) == set(b)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"{first} vs {second}: {k}")
        assert len(a["contact_fn"]) > 20


def test_a_stop_waits_for_the_running_step(run_yade):
    """O.pause() lets O.running read False while the step runs on (a state saved then is half a
    step); runfolder.stop_after_step stops at the step's end."""
    res = run_yade("yade_cases/stop_check.py")
    seen, later = res["pause"]
    assert later == seen + 1  # YADE 2023.02a: the step finished after O.running read False
    seen, later = res["ours"]
    assert later == seen
