"""Direct shear in a split box (seed 1): 3D clumps of synthesised grains, or spheres as the control.

Run: ``yade -n -x -j1 yade_cases/direct_shear.py [RUN_DIR]`` with the parameters below at their
defaults or from a table line (``YADE_BATCH=table:LINE``; run folder
``$RUNS_ROOT/direct_shear/<table>/<description>``); the protocol is :class:`yade_cases.scene.Scene`'s. Methods:
``docs/methods.md#95-direct-shear``.

Geometry: a box L x L (``length`` d50) filled to a height of about ``height`` d50 at a solid
fraction of 0.6, rigid walls (``Box`` bodies, thickness d50), no gravity; side walls frictionless,
the bottom plate and the top platen rough (mu).

Loading: the top platen is YADE's ``TriaxialStressController`` wall (its ``front``; the other
roles are walls that touch nothing), holding sigma_n. Preparation with the preparation friction
(``state``: ``dense`` -> 0, ``loose`` -> mu) until sigma_n is within 1 % and the unbalanced
force below 0.01; then friction mu, the side walls are replaced by two half boxes split at
mid-height with a gap of ``gap`` d50, each with a flange over the opening the shear uncovers;
the lower half and the bottom plate move along +x at v = :func:`analysis.loading.shear_velocity`
of the inertial number asked for a shear zone ``band`` d50 thick, or the whole sample when it is
lower (:meth:`DirectShear.sheared_height`); the upper half is fixed; to a
shear displacement of ``displacement`` x L.

History columns: shear_displacement, x (= shear displacement / L), vertical_displacement,
dilation (= vertical displacement / L), eps_v (= -vertical displacement / initial height), tau and
tau_lower (shear force on the upper half and platen, and on the lower half, over L^2), sigma_n
(platen force / L^2), sigma_bottom, stress_ratio = tau / sigma_n (needs no area correction),
volume, porosity.
"""

import numpy as np
from yade import O, utils

from analysis import loading
from yade_cases import params, sample, scene
from yade_cases.params import Param


class DirectShear(scene.Scene):
    name, kind = "direct_shear", "shear"
    SPEC = {"length": Param(10.0, float, "box side L (d50)", 2.0, 200.0),
            "height": Param(5.0, float, "sample height to fill (d50)", 2.0, 100.0),
            "sigma_n": Param(100e3, float, "normal stress (Pa)", 0.0, None, True),
            "displacement": Param(0.15, float, "shear displacement at the end (L)", 0.0, 0.5, True),
            "gap": Param(0.5, float, "opening between the halves (d50)", 0.0, 2.0),
            "band": Param(loading.SHEAR_BAND, float, "height of the shear zone that sets the shear rate (d50), at most the "
                                       "sample's height", 0.1, 100.0),
            **params.critical_span("shear")}
    SAMPLE_KEYS = ("length", "height", "d50", "spread", "sigma_n", "state", "young", "density", "stress_damping",
                   "seed", "mu")
    TB = None  # wall thickness (m), = d50

    @property
    def L(self):
        return self.P["length"] * self.D50

    def plate(self, lo, hi, mat):
        """A fixed (kinematic) box between corners ``lo`` and ``hi`` (m)."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        i = O.bodies.append(utils.box(tuple((lo + hi) / 2), tuple((hi - lo) / 2), fixed=True, material=mat))
        scene.undamped([i])
        return i

    def top_z(self):
        return float(O.bodies[self.B["top"]].state.pos[2]) - self.D50 / 2

    def bottom_z(self):
        return float(O.bodies[self.B["bottom"]].state.pos[2]) + self.D50 / 2

    def volume(self):
        return self.L * self.L * (self.top_z() - self.bottom_z())

    def sigma_n(self):
        return float(O.forces.f(self.B["top"])[2]) / (self.L * self.L)

    def controller(self):
        """The platen holds sigma_n; the controller's other roles are walls that touch nothing,
        placed so that its areas are L x L."""
        L, B = self.L, self.B
        ids = {"left": B["ref"][0], "right": B["ref"][1], "bottom": B["ref"][2], "top": B["ref"][3],
               "back": B["ref"][4], "front": B["top"]}
        depth = self.top_z() - self.bottom_z()
        v_max = 1e-3 * self.D50 / O.dt * (2 * L + depth) / (3 * depth)  # the controller scales max_vel by 3 d / (w + h + d)
        return scene.stress_controller(ids, {"front"}, 4, (0.0, 0.0, -self.stress), v_max, self.P["stress_damping"])

    # --- preparation ----------------------------------------------------------------------------
    def build(self):
        P, D50, L = self.P, self.D50, self.L
        O.reset()
        rng = np.random.default_rng(int(P["seed"]))
        templates = sample.load_templates(P["templates"], 3)
        mat = scene.material(P["young"], friction={"dense": 0.0, "loose": P["mu"]}[P["state"]], density=P["density"])
        rough = scene.material(P["young"], friction=P["mu"], density=P["density"])
        smooth = scene.material(P["young"], friction=0.0, density=P["density"])
        spread = P["spread"]
        n = loading.box_particles(P["length"], P["height"], spread)
        cell = 1.05 * 2 * max(t["bound"] for t in templates) * D50 * (1 + spread)
        side = max(1, int(L // cell))
        particles, hi = sample.cloud(n, templates, D50, spread, (side, side, None), rng, 3)
        ids, worst = sample.populate(templates, particles, mat, P["density"], 3, 0.0, stretch=(L / hi[0], L / hi[1], 1.0))
        z_top, TB = float(hi[2]), D50
        self.B = {"bottom": self.plate((-TB, -TB, -TB), (L + TB, L + TB, 0), rough),
                  "top": self.plate((0, 0, z_top), (L, L, z_top + TB), rough),
                  "prep_sides": [self.plate((-TB, 0, 0), (0, L, z_top + 2 * TB), smooth),
                                 self.plate((L, 0, 0), (L + TB, L, z_top + 2 * TB), smooth),
                                 self.plate((-TB, -TB, 0), (L + TB, 0, z_top + 2 * TB), smooth),
                                 self.plate((-TB, L, 0), (L + TB, L + TB, z_top + 2 * TB), smooth)],
                  "ref": [scene.dummy_wall(0.0, 0), scene.dummy_wall(L, 0), scene.dummy_wall(0.0, 1),
                          scene.dummy_wall(L, 1), scene.dummy_wall(0.0, 2)]}
        O.dt = self.prep_safety * utils.PWaveTimeStep()
        return {"mat": mat, "smooth": smooth, "ids": ids, "bodies": self.B, "n": n,
                "solid_volume": sample.solid_volume(templates, particles, 3, 0.0), "templates": [t["name"] for t in templates],
                "template_paths": [t["path"] for t in templates if t["path"]], "worst_centroid_offset_over_d": worst}

    def compact(self):
        self.prepare(self.controller(), boxes=True)

    def adopt(self, meta):
        self.B = meta["bodies"]

    def prep_error(self):
        return abs(self.sigma_n() / self.stress - 1)

    def bounds(self):
        d = self.P["displacement"]
        return [-self.L * d, 0.0, self.bottom_z()], [self.L * (1 + d), self.L, self.top_z()]

    # --- loading --------------------------------------------------------------------------------
    def split_box(self, meta):
        """Replace the preparation's side walls by the two half boxes (ids of the lower and upper parts)."""
        smooth, L, TB = meta["smooth"], self.L, self.D50
        for i in meta["bodies"]["prep_sides"]:
            O.bodies.erase(i)
        zb, zt = self.bottom_z(), self.top_z()
        zs, g = 0.5 * (zb + zt), self.P["gap"] * self.D50
        reach = (self.P["displacement"] + 0.05) * L  # flanges cover the opening the shear uncovers
        lower = [self.plate((-TB, 0, zb - TB), (0, L, zs - g / 2), smooth),
                 self.plate((L, 0, zb - TB), (L + TB, L, zs - g / 2), smooth),
                 self.plate((-TB, -TB, zb - TB), (L + TB, 0, zs - g / 2), smooth),
                 self.plate((-TB, L, zb - TB), (L + TB, L + TB, zs - g / 2), smooth),
                 self.plate((-reach, 0, zs - g / 2 - TB), (-TB, L, zs - g / 2), smooth)]
        high = zt + L
        upper = [self.plate((-TB, 0, zs + g / 2), (0, L, high), smooth),
                 self.plate((L, 0, zs + g / 2), (L + TB, L, high), smooth),
                 self.plate((-TB, -TB, zs + g / 2), (L + TB, 0, high), smooth),
                 self.plate((-TB, L, zs + g / 2), (L + TB, L + TB, high), smooth),
                 self.plate((L + TB, 0, zs + g / 2), (L + reach, L, zs + g / 2 + TB), smooth)]
        return {"lower": lower + [self.B["bottom"]], "upper": upper, "split_z": zs}

    def start(self, meta):
        self.adopt(meta)
        scene.set_friction(meta["mat"], self.P["mu"])
        halves = self.split_box(meta)
        self.run.state.update(halves=halves, x0=O.bodies[self.B["bottom"]].state.pos[0], z0=self.top_z(),
                              h0=self.top_z() - self.bottom_z(), porosity0=1 - meta["solid_volume"] / self.volume())
        for i in halves["lower"]:
            O.bodies[i].state.vel = (self.velocity(), 0.0, 0.0)
        return scene.engines(self.controller(), self.P["damping"], self.P["safety"], self.P["dt_update"], boxes=True,
                             energy=True, runners=[scene.PyRunner(command="SCENE.tick()", iterPeriod=int(self.P["history_every"]))])

    def bind(self):
        self.adopt(self.run.state["sample"])
        self.H = self.run.state["halves"]

    def velocity(self):
        return loading.shear_velocity(self.P["inertial"], self.stress, self.P["density"], self.D50, self.sheared_height())

    def sheared_height(self):
        """The height the shear rate is set for (m): the shear zone, ``band`` d50, or the whole
        sample when it is lower (a 4 d50 box shears all of its height: the inertial number of a
        10 d50 zone would be 2.5 times the true one)."""
        height = self.run.state.get("h0", self.P["height"] * self.D50)  # before loading: the height to fill
        return loading.sheared_height(self.P["band"] * self.D50, height)

    def walls(self):
        return sorted(self.H["lower"] + self.H["upper"] + [self.B["top"]])

    def prescribed(self):
        return list(self.H["lower"])

    def x(self):
        return (O.bodies[self.B["bottom"]].state.pos[0] - self.run.state["x0"]) / self.L

    def target(self):
        return self.P["displacement"]

    def loading_steps(self, dt, x0=0.0):
        return max(self.target() - x0, 0.0) * self.L / self.velocity() / dt

    def row(self):
        L, st = self.L, self.run.state
        dx, dz = self.x() * L, self.top_z() - st["z0"]
        sn = self.sigma_n()
        tau = sum(O.forces.f(i)[0] for i in self.H["upper"] + [self.B["top"]]) / (L * L)
        v = self.volume()
        return {"x": dx / L, "shear_displacement": dx, "vertical_displacement": dz, "dilation": dz / L,
                "eps_v": -dz / st["h0"], "tau": tau, "tau_lower": -sum(O.forces.f(i)[0] for i in self.H["lower"]) / (L * L),
                "sigma_n": sn, "stress_ratio": tau / sn if sn > 0 else float("nan"),
                "sigma_bottom": -O.forces.f(self.B["bottom"])[2] / (L * L), "volume": v,
                "porosity": 1 - st["sample"]["solid_volume"] / v}

    def inertial_number(self, row):
        rate = self.velocity() / self.sheared_height()
        return float(loading.inertial_number(rate, max(row["sigma_n"], 1e-30), self.P["density"], self.D50))

    def servo_columns(self):
        return ("sigma_n",)

    def summary_extra(self):
        return {"shear_velocity": self.velocity(), "height0": self.run.state["h0"], "sheared_height": self.sheared_height()}


DirectShear().main()  # YADE runs the file as a script
