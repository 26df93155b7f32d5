"""Drained biaxial compression (seed 2): 2D discs or disc clumps, and a 3D variant (sigma_2 = sigma_3).

Run: ``yade -n -x -j1 yade_cases/biaxial.py [RUN_DIR]`` with the parameters below at their
defaults or from a table line (``YADE_BATCH=table:LINE``; the run folder is then
``$RUNS_ROOT/biaxial/<table>/<description>``); the protocol is :class:`yade_cases.scene.Scene`'s. Methods:
``docs/methods.md#94-drained-biaxial-compression``.

Geometry: a box of height:width 2:1 (axial axis y; in 3D also depth = width), rigid frictionless
walls (``Wall``), no gravity. 2D: particles in the x-y plane with three degrees of freedom,
stresses = wall force / (wall length x thickness t = d50); the controller's depth is held by two
walls that touch nothing at z = -+ t/2.

Loading (YADE's ``TriaxialStressController``): preparation with every wall stress-controlled at
sigma_3 and the preparation friction (``state``: ``dense`` -> 0, ``loose`` -> mu), until the
stresses are within 1 % and the unbalanced force below 0.01; then friction mu, the two axial
walls move together at the true axial strain rate of the inertial number asked
(:func:`analysis.loading.strain_rate` with p = sigma_3), the lateral walls (x, and z in 3D) hold
sigma_3, to the (engineering) axial strain ``strain``.

History columns: eps1, eps3, eps2 (3D) (engineering strains, compression positive), eps_v = 1 - V/V0
(the volume change relative to the start of loading, contraction positive; the sum of the
engineering strains would be it only at small strain: at 40 % axial strain a sample of constant
volume has eps_1 + eps_3 = -0.27), sigma1, sigma3, sigma2 (3D;
each the mean of its two walls, Pa), stress_ratio = (s1 - s3) / (s1 + s3), volume, porosity.
"""
import math

from yade import O, utils

from yade_cases import biaxial_base, scene
from yade_cases.biaxial_base import AXIAL


class Biaxial(biaxial_base.BiaxialBase):
    name = "biaxial"
    SAMPLE_KEYS = ("n", "dim", "d50", "spread", "sigma3", "state", "young", "density", "wall_stiffness",
                   "stress_damping", "seed", "mu")

    # --- geometry -------------------------------------------------------------------------------
    def extent(self, ax):
        """Distance between the two walls normal to axis ``ax`` (m); 2D depth is the thickness."""
        lo, hi = self.W[ax]
        return float(O.bodies[hi].state.pos[ax] - O.bodies[lo].state.pos[ax])

    def area(self, ax):
        return math.prod(self.extent(a) for a in range(3) if a != ax)

    def wall_stress(self, ax):
        """Compressive stress on the two walls normal to ``ax``, their mean (Pa)."""
        lo, hi = self.W[ax]
        return 0.5 * (float(O.forces.f(hi)[ax]) - float(O.forces.f(lo)[ax])) / self.area(ax)

    def stresses(self):
        return {ax: self.wall_stress(ax) for ax in self.axes()}

    def bounds(self):
        lo = [O.bodies[self.W[a][0]].state.pos[a] if a in self.axes() else 0.0 for a in range(3)]
        hi = [O.bodies[self.W[a][1]].state.pos[a] if a in self.axes() else 0.0 for a in range(3)]
        return lo, hi

    def walls(self):
        return sorted(i for a in self.axes() for i in self.W[a])

    def controller(self, loading: bool):
        """The stress controller: every wall at sigma_3 (preparation), or the axial walls at the
        strain rate and the lateral ones at sigma_3 (loading)."""
        mask = sum(1 << a for a in (self.lateral() if loading else self.axes()))
        goals = [-self.stress if mask & (1 << a) else 0.0 for a in range(3)]
        if loading:
            goals[AXIAL] = -self.rate()  # strain-controlled axis
        ids = {role: self.W[ax][0 if role in ("left", "bottom", "back") else 1] for role, ax in scene.ROLES.items()}
        active = {role for role, ax in scene.ROLES.items() if ax in self.axes()}
        return scene.stress_controller(ids, active, mask, goals, 1e-3 * self.D50 / O.dt, self.P["stress_damping"])

    # --- preparation ----------------------------------------------------------------------------
    def build(self):
        P, D50 = self.P, self.D50
        O.reset()
        made = self.particles()
        wall_mat = scene.material(P["young"] * P["wall_stiffness"], friction=0.0, density=P["density"])
        W = {}
        for ax in self.axes():
            W[ax] = (O.bodies.append(utils.wall(0.0, axis=ax, sense=1, material=wall_mat)),
                     O.bodies.append(utils.wall(float(made["hi"][ax]), axis=ax, sense=-1, material=wall_mat)))
        if self.DIM == 2:  # the controller's depth: the disc thickness, between walls that touch nothing
            W[2] = (scene.dummy_wall(-D50 / 2, 2), scene.dummy_wall(D50 / 2, 2))
        scene.undamped([i for pair in W.values() for i in pair])
        self.W = W
        O.dt = self.prep_safety * utils.PWaveTimeStep()
        return {**self.sample_record(made), "walls": {str(a): list(v) for a, v in W.items()}}

    def compact(self):
        self.prepare(self.controller(loading=False), walls=True)

    def adopt(self, meta):
        self.W = {int(a): tuple(v) for a, v in meta["walls"].items()}

    # --- loading --------------------------------------------------------------------------------
    def bind(self):
        self.adopt(self.run.state["sample"])
        super().bind()

    def start(self, meta):
        self.adopt(meta)
        return super().start(meta)


Biaxial().main()  # YADE runs the file as a script
