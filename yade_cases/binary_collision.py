"""Head-on collision of two equal spheres: checks YADE's linear contact law against closed forms.

Run: ``yade -n -x -j1 yade_cases/binary_collision.py [OUT.json]`` with the parameters young (Pa),
radius (m) and speed (m/s) at their defaults or from a table line (``YADE_BATCH=table:LINE``,
``yade-batch yade_cases/tables/binary_collision.table yade_cases/binary_collision.py``); without
OUT.json the result goes to the run folder (:func:`yade_cases.runfolder.run_dir`).

With the linear law (``Ip2_FrictMat_FrictMat_FrictPhys``: kn = E r for two equal spheres of
radius r) and no damping, the contact is a harmonic half-period: duration
``t_c = pi sqrt(m_eff / kn)`` with ``m_eff = m / 2``, and the spheres separate with the speed they
came in with (restitution 1). The later scenes choose their time step and stiffness from these
relations. The scene contains only what the check needs: no gravity, no damping, no walls.
"""
import math
import sys

from yade import O, utils

from shapes import records
from yade_cases import params as parameters, runfolder, scene
from yade_cases.params import Param

params = parameters.read("binary_collision", {"young": Param(1e8, float, "E (Pa)", 0.0, None, True),
                                             "radius": Param(1e-3, float, "sphere radius (m)", 0.0, None, True),
                                             "speed": Param(0.1, float, "approach speed (m/s)", 0.0, None, True)})
young, radius, speed = params["young"], params["radius"], params["speed"]
out = sys.argv[1] if len(sys.argv) > 1 else runfolder.run_dir(params, "binary_collision") / "result.json"
density = 2650.0

O.reset()
mat = scene.material(young, friction=0.0, density=density)
a = O.bodies.append(utils.sphere((-radius * 1.001, 0, 0), radius, material=mat))
b = O.bodies.append(utils.sphere((radius * 1.001, 0, 0), radius, material=mat))
O.bodies[a].state.vel = (speed, 0, 0)
O.bodies[b].state.vel = (-speed, 0, 0)
O.engines = scene.engines(damping=0.0)
mass = O.bodies[a].state.mass
kn = young * radius  # 2 E r E r / (E r + E r)
t_c = math.pi * math.sqrt(0.5 * mass / kn)
O.dt = t_c / 2000.0

t_start = t_end = None
max_overlap = 0.0
for _ in range(20000):
    O.step()
    gap = (O.bodies[b].state.pos[0] - O.bodies[a].state.pos[0]) - 2 * radius
    if gap < 0:
        max_overlap = max(max_overlap, -gap)
        if t_start is None:
            t_start = O.time
    elif t_start is not None:
        t_end = O.time
        break

result = {
    "yade_version": version,  # noqa: F821  (YADE's builtin)
    "description": params["description"],
    "young": young, "radius": radius, "speed": speed, "mass": mass, "kn": kn, "dt": O.dt,
    "contact_duration": None if t_end is None else t_end - t_start,
    "contact_duration_closed_form": t_c,
    "restitution": O.bodies[b].state.vel[0] / speed,  # b came in at -speed
    "max_overlap": max_overlap,
    "max_overlap_closed_form": 2 * speed * math.sqrt(0.5 * mass / kn),  # v_rel sqrt(m_eff / kn)
    "final_positions": [repr(O.bodies[i].state.pos[0]) for i in (a, b)],
}
records.write_json(out, result)
