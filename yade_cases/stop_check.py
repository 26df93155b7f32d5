"""Whether a stop leaves the scene between two whole steps.

Run: ``yade -n -x -j1 yade_cases/stop_check.py OUT.json``. One engine, a runner that takes 0.3 s
a step; the loop is stopped 0.1 s into a step, once with ``O.pause()`` and once with
:func:`yade_cases.runfolder.stop_after_step`, and the iteration count read when ``O.running``
turns False and again 0.6 s later. ``OUT.json``: the two counts of each (``pause``, ``ours``).
"""
import sys
import time

from yade import O, PyRunner

from shapes import records
from yade_cases import runfolder


def counts(stop) -> list:
    O.run()
    time.sleep(0.1)
    stop()
    while O.running:
        time.sleep(0.01)
    seen = O.iter
    time.sleep(0.6)
    return [seen, O.iter]


O.engines = [PyRunner(command="import time; time.sleep(0.3)", iterPeriod=1)]
records.write_json(sys.argv[1], {"pause": counts(O.pause), "ours": counts(runfolder.stop_after_step)})
