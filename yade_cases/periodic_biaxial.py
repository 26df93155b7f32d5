"""Drained biaxial compression in a periodic cell (issue 13): the critical-state values without
walls, on the same skeleton and with the same parameters and history columns as
``yade_cases/biaxial.py`` (whose walled runs keep the localisation pictures).

Run: ``yade -n -x -j1 yade_cases/periodic_biaxial.py [RUN_DIR]``, parameters and tables as for
``yade_cases/biaxial.py``; methods: ``docs/methods.md#941-periodic-cell``.

Geometry: YADE's periodic cell (``O.periodic``), no walls, no gravity; the particles start on the
walled scene's lattice (2:1, height:width), which becomes the cell. 2D: one layer of discs or
disc clumps at z = 0 with z translation and x, y rotations blocked (``blockedDOFs = "zXY"``). The
cell's z period cannot be the disc thickness t = d50 (YADE's periodic collider needs every period
longer than twice a body's span, or a disc would touch its own image), so it is
:data:`DEPTH` lattice cells long; stresses are stated per the thickness t as in the walled scene:
the sample volume is area x t and the controller's goal is sigma_3 t / L_z (the cell's own stress
is per L_z).

Loading (YADE's ``PeriTriaxController``, C++ every step, the stress measured every step,
``globUpdate = 1``, ``growDamping`` = ``stress_damping``; :meth:`PeriodicBiaxial.cell_mass`): preparation with the in-plane axes (3D:
all three) stress-controlled at sigma_3 and the 2D depth strain-controlled at zero, at the
preparation friction, until the stresses are within 1 % and the unbalanced force below 0.01 (the
walled scene's criterion); then friction mu, the axial axis y strain-controlled at the true strain
rate of the inertial number asked (``maxStrainRate`` of a goal beyond any target: the cell's
velocity gradient is exactly -rate), the lateral x (3D: also z) at sigma_3. The stress-controlled
axes change at most by 2e-3 d50 per step, as the walled scene's two walls.

History columns as ``yade_cases/biaxial.py``'s: strains from the cell's lengths (``hSize``),
stresses from YADE's ``getStress`` of the cell over the sample volume (compression positive),
eps_v = 1 - V/V0. The escape guard has no box here (:meth:`PeriodicBiaxial.bounds`); positions are
YADE's, which a periodic cell does not wrap, so displacements between snapshots are continuous
(the localisation analysis reads them as they are).
"""
import math

from yade import O, utils
from yade.minieigenHP import Matrix3
from yade.wrapper import PeriTriaxController

from yade_cases import biaxial_base, measure
from yade_cases.biaxial_base import AXIAL

#: The 2D cell's z period in lattice cells (each wider than any particle): longer than YADE's
#: periodic collider's 2.1 body spans.
DEPTH = 3
#: Largest change of a stress-controlled cell length per step (d50), the walled scene's two walls' 1e-3 each.
MAX_STEP = 2e-3
#: The loading cell's period of oscillation against the sample's affine stiffness (steps).
PERIOD = 50
#: Log strain beyond any target (0.6 engineering is -0.92): the axial goal the cell never reaches.
FAR = 1.5


class PeriodicBiaxial(biaxial_base.BiaxialBase):
    name = "periodic_biaxial"
    SAMPLE_KEYS = ("n", "dim", "d50", "spread", "sigma3", "state", "young", "density", "stress_damping", "seed", "mu")
    WALLS = False
    CONTROLLER, WORK_SIGN = PeriTriaxController, 1  # its externalWork is the cell's stress power: the work on the sample

    def resume_servo(self) -> None:
        """Nothing: ``PeriTriaxController`` keeps its state in the saved scene (a resumed cell's
        stresses equal the uninterrupted ones over the next 30 steps, measured on 150 discs)."""

    # --- geometry -------------------------------------------------------------------------------
    def cell_length(self, ax: int) -> float:
        """The cell's period along ``ax`` (m)."""
        return float(O.cell.hSize[ax, ax])

    def extent(self, ax):
        """The cell's length along ``ax`` (m); 2D depth is the disc thickness t = d50."""
        return self.D50 if self.DIM == 2 and ax == 2 else self.cell_length(ax)

    def scale(self) -> float:
        """The cell's stress over the sample's (t / L_z in 2D, 1 in 3D)."""
        return self.volume() / float(O.cell.hSize.determinant())

    def stresses(self):
        """YADE's stress of the cell (``getStress``: branches to the touching images) over the
        sample volume, compression positive (Pa)."""
        s = utils.getStress(self.volume())
        return {ax: -float(s[ax, ax]) for ax in self.axes()}

    def bounds(self):
        """No box: the cell has no boundary a particle could leave."""
        return [-math.inf] * 3, [math.inf] * 3

    def walls(self):
        return []

    def controller(self, loading: bool):
        """``PeriTriaxController``: the in-plane axes at sigma_3 (preparation), or the axial axis at
        the strain rate and the lateral ones at sigma_3 (loading); other axes held at their strain."""
        mask = sum(1 << a for a in (self.lateral() if loading else self.axes()))
        strain = [math.log(float(O.cell.trsf[a, a])) for a in range(3)]
        goal = [-self.stress * self.scale() if mask & (1 << a) else strain[a] for a in range(3)]
        cap = [MAX_STEP * self.D50 / (O.dt * self.cell_length(a)) for a in range(3)]
        if loading:
            goal[AXIAL], cap[AXIAL] = strain[AXIAL] - FAR, self.rate()
        dyn = {"dynCell": True, "mass": self.cell_mass()} if loading else {"dynCell": False}
        return PeriTriaxController(stressMask=mask, goal=goal, maxStrainRate=cap, globUpdate=1,
                                   growDamping=self.P["stress_damping"], label="controller", **dyn)

    def cell_mass(self) -> float:
        """The loading's cell mass (Pa s^2): the stress-controlled lengths accelerate at (goal -
        stress) / mass, an integral servo that holds sigma_3 without lag at a steady lateral rate
        (the proportional servo of ``dynCell = False`` lags by its rate over a gain in the wrong
        units: 6 % at 100 kPa, I = 1e-3 on 150 discs). The mass makes the cell's period
        :data:`PERIOD` steps of the present time step against the sample's affine stiffness
        M = max_a sum_c (kn n_a^2 + ks (1 - n_a^2)) l_a^2 / V_cell (an upper bound of the true one,
        so the true period is longer)."""
        h = O.cell.hSize
        stiff = [0.0, 0.0, 0.0]
        for i in O.interactions:
            if not i.isReal:
                continue
            n, ph = i.geom.normal, i.phys
            arm = O.bodies[i.id2].state.pos + measure.image_shift(i) - O.bodies[i.id1].state.pos
            for a in self.lateral():
                stiff[a] += (ph.kn * n[a] ** 2 + ph.ks * (1 - n[a] ** 2)) * arm[a] ** 2
        modulus = max(stiff) / float(h.determinant())
        return modulus * (PERIOD * O.dt / (2 * math.pi)) ** 2

    # --- preparation ----------------------------------------------------------------------------
    def build(self):
        O.reset()
        O.periodic = True
        made = self.particles()
        hi = [float(h) for h in made["hi"]]
        if self.DIM == 2:
            hi[2] = DEPTH * made["lattice"]
        O.cell.hSize = Matrix3(hi[0], 0, 0, 0, hi[1], 0, 0, 0, hi[2])
        O.dt = self.prep_safety * utils.PWaveTimeStep()
        return self.sample_record(made)

    def compact(self):
        self.prepare(self.controller(loading=False), walls=False)


PeriodicBiaxial().main()  # YADE runs the file as a script
