"""The skeleton every YADE scene shares (runs inside YADE): materials and contact law, engines,
YADE's stress controller, and :class:`Scene`, the one
protocol of a test.

A scene file is its geometry, its loading and its own history columns: a subclass of
:class:`Scene` that declares its parameters (:class:`yade_cases.params.Param`, checked with the
shared ones before anything is written) and fills in the hooks. The protocol is:

1. parameters read and checked (:mod:`yade_cases.params`; a bad one exits with status 2 and
   writes nothing), the run folder locked and resumed if it holds a checkpoint
   (:mod:`yade_cases.runfolder`);
2. preparation (cached by :func:`yade_cases.sample.cached`): the scene's :meth:`Scene.build`
   makes the cloud and walls, and its :meth:`Scene.compact` compacts it (:meth:`Scene.prepare`)
   under YADE's stress controller until :meth:`Scene.settled`; a signal then saves the partly
   compacted scene, from which a rerun goes on;
3. loading: :meth:`Scene.start` sets it up once; every ``history_every`` steps one ``PyRunner``
   calls :meth:`Scene.tick`: a history row (the scene's :meth:`Scene.row` plus the energy balance;
   the Love-Weber stress and coordination every ``micro_every`` rows), the guards every
   ``guard_every`` rows (:mod:`yade_cases.guards`), a snapshot at equal increments of the loading
   variable, and the finish (:meth:`Scene.finish`, one summary writer) at its target, or earlier,
   with a last snapshot, once the history ends at the critical state of :mod:`analysis.strength`
   over its window and over twice that window (``stop_at_critical``, checked with the guards,
   never before ``critical_from``).

Per step only YADE's C++ engines run: contact detection, the linear law, the stress and strain
control (``TriaxialStressController``: stress-controlled walls follow (F - F_goal) / k of their
own contact stiffness, damped, strain-controlled walls move at the strain rate asked), the time
step (``GlobalStiffnessTimeStepper`` every ``dt_update`` steps, safety ``safety``), the
integrator, and YADE's energy tracker.

Materials and contact: ``FrictMat`` with the linear law (``Ip2_FrictMat_FrictMat_FrictPhys``,
``Law2_ScGeom_FrictPhys_CundallStrack``: kn = 2 E1 r1 E2 r2 / (E1 r1 + E2 r2), ks = poisson kn,
Coulomb friction); no gravity.

Clumps get the union's mass and inertia (:func:`yade_cases.sample.insert_clump`).
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from yade import O, utils
from yade.minieigenHP import Vector3
from yade.wrapper import (Bo1_Box_Aabb, Bo1_Sphere_Aabb, Bo1_Wall_Aabb, ForceResetter, FrictMat,
                          GlobalStiffnessTimeStepper, Ig2_Box_Sphere_ScGeom, Ig2_Sphere_Sphere_ScGeom,
                          Ig2_Wall_Sphere_ScGeom, InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack,
                          NewtonIntegrator, PyRunner, TriaxialStressController)

from analysis import strength
from yade_cases import guards, measure, params, runfolder, sample

_T0 = time.perf_counter()  # the scene's start, for the benchmark's set-up time


def material(young: float, friction: float, density: float, poisson: float = 0.5) -> int:
    """Append a ``FrictMat`` (E in Pa, friction coefficient mu, density in kg/m^3, ks/kn ratio)."""
    return O.materials.append(FrictMat(young=young, poisson=poisson, frictionAngle=float(np.arctan(friction)),
                                       density=density))


def engines(controller=None, damping: float = 0.0, safety: float | None = None, dt_update: int = 100,
            walls: bool = False, boxes: bool = False, energy: bool = False, runners=()) -> list:
    """The engine list: contact detection (sphere-sphere, sphere-wall when ``walls``, sphere-box
    when ``boxes``), the linear law, the time step from the contact stiffness
    (``GlobalStiffnessTimeStepper``, ``safety``, every ``dt_update`` steps; none when ``safety``
    is None: the caller's fixed ``O.dt``), the stress ``controller`` (if any), integration, then
    ``runners`` (our ``PyRunner``s, at their own periods).
    ``energy``: YADE tracks the elastic energy, friction and damping dissipation (``O.energy``)."""
    O.trackEnergy = bool(energy)
    bounds, geoms = [Bo1_Sphere_Aabb()], [Ig2_Sphere_Sphere_ScGeom()]
    if walls:
        bounds.append(Bo1_Wall_Aabb())
        geoms.append(Ig2_Wall_Sphere_ScGeom())
    if boxes:
        bounds.append(Bo1_Box_Aabb())
        geoms.append(Ig2_Box_Sphere_ScGeom())
    return [ForceResetter(), InsertionSortCollider(bounds),
            InteractionLoop(geoms, [Ip2_FrictMat_FrictMat_FrictPhys()], [Law2_ScGeom_FrictPhys_CundallStrack(traceEnergy=energy)]),
            *([GlobalStiffnessTimeStepper(timestepSafetyCoefficient=safety, timeStepUpdateInterval=int(dt_update),
                                     maxDt=rotation_cap())]
              if safety is not None else []),
            *([controller] if controller is not None else []), NewtonIntegrator(damping=damping), *runners]


def engine_shares(engines: list, steps: int) -> dict:
    """Each engine's share of the time of ``steps`` steps run with ``engines``, by YADE's own timing
    (``O.timingEnabled``; ``execTime`` in ns): its label, else its type's name, our ``PyRunner``s
    summed as one. The timing is switched off again."""
    O.engines = engines
    for e in engines:
        e.execTime, e.execCount = 0, 0
    O.timingEnabled = True
    try:
        O.run(steps, True)
    finally:
        O.timingEnabled = False
    spent: dict = {}
    for e in engines:
        name = "PyRunner" if isinstance(e, PyRunner) else (e.label or type(e).__name__)
        spent[name] = spent.get(name, 0) + e.execTime
    total = sum(spent.values()) or 1
    return {k: v / total for k, v in spent.items()}


#: Fraction of the one-contact rotational period of :func:`rotation_cap` that caps the time step.
ROTATION_CAP = 1.0


def rotation_cap(fraction: float = ROTATION_CAP) -> float:
    """A cap on the time step from each particle's rotation (s): GlobalStiffnessTimeStepper counts a
    clump member's rotational stiffness about the member's own centre, so for a clump of small
    members far from its centroid it overestimates the stable step (unstable preparations of the
    bundled real grains' 10-disc clumps). Each particle (smallest principal inertia I, reach rho =
    largest centre distance + radius from its centroid) gets one contact of the stiffest kind,
    k = 2 E r_max, at the lever arm rho: ``fraction * min_p sqrt(I / (k rho^2))``. Compact shapes
    (discs, seed 2's clumps) are bound by translation well below it. In 2D I is J/2: the cap was
    validated there while a 2D particle's tilt moment (J/2) was its smallest, and with J (since
    :func:`yade_cases.sample.planar`) the stability suite's clumps of 20 members down to 0.02 r_eq
    left the box in their preparation."""
    dt = math.inf
    for pid, members in measure.particles().items():
        st = O.bodies[pid].state
        k = 2 * max(b.material.young * b.shape.radius for b in members)
        c = st.pos
        reach = max((b.state.pos - c).norm() + b.shape.radius for b in members)
        inertia = min(st.inertia[0], st.inertia[1], st.inertia[2]) if len(members) > 1 or st.inertia[2] > 0 else 0.0
        if "X" in st.blockedDOFs and "Y" in st.blockedDOFs:  # 2D: J/2, where the lamina's tilt moment put it
            inertia *= 0.5
        if inertia > 0:
            dt = min(dt, math.sqrt(inertia / (k * reach ** 2)))
    return fraction * dt if math.isfinite(dt) else 1e300


def scale_inertia(factor: float) -> None:
    """Multiply every particle's moments of inertia by ``factor`` (the shearing's
    ``rotational_inertia``, a knob of the paired numerical study: how much the rotations' inertia
    moves a quasi-static result), and the time stepper's cap with them (:func:`rotation_cap`)."""
    for pid in measure.particles():
        st = O.bodies[pid].state
        st.inertia = st.inertia * factor
    find(GlobalStiffnessTimeStepper).maxDt = rotation_cap()


def find(kind):
    """The engine of type ``kind`` in ``O.engines``."""
    return next(e for e in O.engines if isinstance(e, kind))


#: The stress controller's wall roles, and the axis each is normal to.
ROLES = {"left": 0, "right": 0, "bottom": 1, "top": 1, "back": 2, "front": 2}


def dummy_wall(position: float, axis: int) -> int:
    """A wall that touches nothing (no bounding box): it gives the stress controller a reference
    position where the scene has no wall (2D depth, the direct-shear box's sides)."""
    i = O.bodies.append(utils.wall(position, axis=axis))
    O.bodies[i].bounded = False
    O.bodies[i].shape.color = (0.5, 0.5, 0.5)
    return i


def stress_controller(ids: dict, active: set, stress_mask: int, goals, max_vel: float, stress_damping: float):
    """YADE's ``TriaxialStressController`` on the walls ``ids`` (role -> body id, every role of
    :data:`ROLES`), moving only the ``active`` ones. ``stress_mask``: bit k set -> ``goals[k]`` is
    a stress on axis k (Pa, negative in compression), else a strain rate (1/s, negative in
    compression); ``max_vel`` caps the walls' speed (m/s)."""
    c = TriaxialStressController(thickness=0.0, internalCompaction=False, stressMask=stress_mask,
                                 goal1=goals[0], goal2=goals[1], goal3=goals[2], max_vel=max_vel,
                                 stressDamping=stress_damping, label="controller")
    for role in ROLES:
        setattr(c, f"wall_{role}_id", int(ids[role]))
        setattr(c, f"wall_{role}_activated", role in active)
    return c


def undamped(ids) -> None:
    """Mark prescribed-motion bodies (walls) as not damped: damping changes nothing on them, but
    YADE would count |F| |v| damping dt of a moving wall as dissipated energy."""
    for i in ids:
        O.bodies[i].state.isDamped = False


def set_friction(mat: int, mu: float) -> None:
    """Set material ``mat``'s friction coefficient to ``mu``, existing contacts included: every real
    interaction gets the smaller of its two bodies' material friction (the rule of
    ``Ip2_FrictMat_FrictMat_FrictPhys``), so frictionless walls stay frictionless."""
    O.materials[mat].frictionAngle = math.atan(mu)
    for i in O.interactions:
        if i.isReal:
            i.phys.tangensOfFrictionAngle = min(math.tan(O.bodies[i.id1].material.frictionAngle),
                                                math.tan(O.bodies[i.id2].material.frictionAngle))


#: Columns every history has (the summary reads them): the loading variable, the mobilised stress
#: ratio, the volumetric strain (contraction positive).
GENERIC = ("x", "stress_ratio", "eps_v")
#: Columns measured every ``micro_every`` rows (NaN between): loops over all contacts in Python.
MICRO = ("sxx", "syy", "szz", "sxy", "sxz", "coordination")
#: The start of the loading, as a fraction of the target, over which the servo error is not
#: counted in ``servo_max_error`` and the energy balance not yet summed (the walls take up the new
#: friction's and the strain rate's stress change).
TRANSIENT = 0.02


def resume_step(controller) -> None:
    """Run a reloaded scene's first step with ``controller``'s wall stiffnesses summed anew.

    ``TriaxialStressController`` does not save its wall stiffnesses: it sums them every
    ``stiffnessUpdateInterval`` steps, and until then moves a wall of zero stiffness at its
    largest velocity. Reloaded as saved, a 150-disc biaxial test's wall forces swung by up to
    29 % from the uninterrupted ones over the next 25 steps (in CI, sigma_3 10.8 % off at the
    first history row stopped a resumed run). With the stiffnesses summed on the first step they
    follow within 0.75 % (the controller's memory of its last translation is not saved either):
    ``yade_cases/resume_check.py`` measures both.
    """
    every, controller.stiffnessUpdateInterval = controller.stiffnessUpdateInterval, 1
    O.run(1, True)
    controller.stiffnessUpdateInterval = every


class Scene:
    """One test on the shared protocol. A subclass sets :attr:`name`, :attr:`kind`
    (:data:`analysis.loading.KINDS`), :attr:`SPEC` (its own parameters) and the hooks below."""

    name = "scene"
    kind = "biaxial"
    SPEC: dict = {}
    #: keys of the parameters that make the prepared sample (its cache key, with the templates' hashes)
    SAMPLE_KEYS: tuple = ()
    #: YADE's stress controller of the loading, and the sign that makes its ``externalWork`` the
    #: work done on the sample (``TriaxialStressController`` sums the particles' work on the walls: -1)
    CONTROLLER, WORK_SIGN = TriaxialStressController, -1

    def __init__(self):
        try:
            spec = {**params.SHARED, **self.SPEC}
            P = params.read(self.name, spec)
            self.check(P)
        except (params.ParamError, sample.SampleError) as err:
            print(f"[{self.name}] refused before any work: {err}", file=sys.stderr, flush=True)
            sys.exit(runfolder.EXIT["bad_parameter"])
        self.P, self.D50 = P, P["d50"]
        self.prep_safety = P["prep_safety"] if P["prep_safety"] > 0 else P["safety"]
        self.prep_damping = P["prep_damping"] if P["prep_damping"] >= 0 else P["damping"]
        self.stress = params.confining_stress(P)
        out = Path(sys.argv[1]) if len(sys.argv) > 1 else runfolder.run_dir(P, self.name)
        self.run = runfolder.Run(self.name, P, out, params.record(self.name, self.kind, P),
                                 defaults={k: p.default for k, p in spec.items()})
        import __main__
        __main__.SCENE = self  # the PyRunners call SCENE.tick() / SCENE.prep_tick()
        self.prep_failed = None
        self.suspend = None  # saves a partly compacted sample (sample.cached), during the compaction

    # --- hooks ---------------------------------------------------------------------------------
    def check(self, P: dict) -> None:
        """Refuse (:class:`yade_cases.params.ParamError`) a combination of values that cannot run."""
        sample.load_templates(P["templates"], self.dim(P))

    def dim(self, P: dict) -> int:
        return 3

    def build(self) -> dict:
        """Cloud and walls of a fresh scene; returns the JSON-able sample record (:meth:`compact`
        follows)."""
        raise NotImplementedError

    def compact(self) -> None:
        """Compact the built sample: :meth:`prepare` with the scene's controller of the preparation."""
        raise NotImplementedError

    def adopt(self, meta: dict) -> None:
        """Take the scene's body ids from a sample record (built, partly compacted or cached)."""

    def start(self, meta: dict) -> list:
        """Set up the loading once after the preparation; returns its engine list."""
        raise NotImplementedError

    def bind(self) -> None:
        """Bind the scene's ids from ``self.run.state`` (fresh or resumed)."""

    def x(self) -> float:
        """The loading variable (axial strain, or shear displacement / L)."""
        raise NotImplementedError

    def target(self) -> float:
        raise NotImplementedError

    def row(self) -> dict:
        """The scene's history columns, :data:`GENERIC` included."""
        raise NotImplementedError

    def bounds(self):
        """(lo, hi) corners (3,) of the box the particles must stay in (m)."""
        raise NotImplementedError

    def volume(self) -> float:
        raise NotImplementedError

    def walls(self) -> list:
        """Ids of the walls the snapshots record."""
        raise NotImplementedError

    def servo_columns(self) -> tuple:
        """History columns of the controlled stresses (Pa)."""
        raise NotImplementedError

    def loading_steps(self, dt: float, x0: float = 0.0) -> float:
        """Steps of the loading from ``x0`` to the target at the time step ``dt`` (s)."""
        raise NotImplementedError

    def steps_needed(self) -> float:
        """Steps of the rest of the loading at the loading's time step."""
        return self.loading_steps(self.dt_estimate(), self.x())

    def dt_estimate(self) -> float:
        """The loading's time step: the present one, or at the start of a loading whose safety
        differs from the preparation's, the one the time stepper is moving to (s)."""
        at_start = not self.run.resumed and O.iter == self.run.state["it0"]
        return O.dt * (self.P["safety"] / self.prep_safety if at_start else 1.0)

    def prep_error(self) -> float:
        """Largest relative error of the controlled stresses during the preparation."""
        raise NotImplementedError

    def summary_extra(self) -> dict:
        return {}

    # --- preparation ---------------------------------------------------------------------------
    def compact_sample(self, resumed: bool, suspend) -> None:
        """:func:`yade_cases.sample.cached`'s compaction: :meth:`compact` the built sample, or go on
        with a partly compacted one (``resumed``: its engines are the saved scene's); ``suspend()``
        saves it, should a signal come."""
        self.suspend = suspend
        if resumed:
            self.resume_servo()
            self.settle()
        else:
            self.compact()
        self.suspend = None

    def prepare(self, controller, walls: bool = False, boxes: bool = False) -> None:
        """Compact under ``controller`` until :meth:`settled` (:meth:`settle`)."""
        O.dt = self.prep_safety * utils.PWaveTimeStep()
        # refused up front, before any step: too soft a contact, or a loading longer than max_steps
        # (counted at this first step, which the time stepper only lengthens)
        guards.check_inputs(self.run, self.P["young"], self.stress, self.loading_steps(O.dt), self.P["max_steps"])
        O.engines = engines(controller, self.prep_damping, self.prep_safety, self.P["dt_update"], walls=walls,
                            boxes=boxes, runners=[PyRunner(command="SCENE.prep_tick()", iterPeriod=100)])
        self.settle()

    def settle(self) -> None:
        """Run the compaction's engines until :meth:`settled`; a crossed limit ends the run here
        (summary, exit status 3)."""
        self._last_prep_print = -math.inf  # the first progress line comes at once: the preparation has started
        self.go_until_paused()
        if self.prep_failed:
            self.run.finish(f"stopped in preparation at iteration {O.iter}: {self.prep_failed}")
            sys.exit(self.run.exit_code)

    def prep_tick(self) -> None:
        if O.iter % 1000 < 100:
            lo, hi = self.bounds()
            self.prep_failed = guards.prep_guard(lo, hi, self.D50, self.stress, self.volume(), self.P["prep_max_iterations"])
            if self.prep_failed:
                return runfolder.stop_after_step()
        if self.settled(self.prep_error()):
            runfolder.stop_after_step()

    def settled(self, error: float) -> bool:
        """Compaction is done when the controlled stresses are within 1 % (``error``, the largest
        relative error) and the unbalanced force ratio is below 0.01; prints progress meanwhile."""
        unbalanced, error = float(utils.unbalancedForce()), float(error)
        if O.iter > 1000 and error < 0.01 and unbalanced < 0.01:
            return True
        if time.time() - self._last_prep_print > self.run.every:
            self._last_prep_print = time.time()
            print(f"[{self.run.label}] preparation: iter {O.iter}, stress error {error:.3f}, unbalanced {unbalanced:.3g}",
                  flush=True)
        return False

    def cache_key(self) -> dict:
        key = {k: self.P[k] for k in self.SAMPLE_KEYS} | {"damping": self.prep_damping, "safety": self.prep_safety,
                                                           "dt_update": self.P["dt_update"]}
        key["templates"] = [t["hash"] for t in sample.load_templates(self.P["templates"], self.dim(self.P))]
        return key

    # --- the protocol --------------------------------------------------------------------------
    def main(self) -> None:
        """Prepare (or load the cached sample, or resume), load to the target, exit with the run's code."""
        run = self.run
        if not run.resumed:
            meta = sample.cached(self.name, self.cache_key(), self.build, self.compact_sample, self.adopt)
            run.state.update(sample=meta, it0=O.iter, x_next=0.0)
            O.engines = self.start(meta)
            find(GlobalStiffnessTimeStepper).timestepSafetyCoefficient = self.P["safety"]
            find(NewtonIntegrator).damping = self.P["damping"]
            if self.P["rotational_inertia"] != 1.0:
                scale_inertia(self.P["rotational_inertia"])
        self.bind()
        self.energy = measure.Energy(run.state.setdefault("energy", {}), find(self.CONTROLLER), self.prescribed(),
                                     work_sign=self.WORK_SIGN)
        guards.check_inputs(run, self.P["young"], self.stress, self.steps_needed(), self.P["max_steps"])
        bench = int(os.environ.get("YADE_CASES_BENCHMARK", "0"))
        if bench:
            self.benchmark(bench)
        if run.resumed:  # once bound: the step may be one of the runners' (tick), even the last
            self.resume_servo()
        if not run.finished:
            self.go_until_paused()
        sys.exit(run.exit_code)

    def resume_servo(self) -> None:
        """After a resume, the first step with the servo made whole (:func:`resume_step`); a
        scene whose controller keeps its whole state in the saved scene overrides this."""
        resume_step(find(TriaxialStressController))

    def prescribed(self) -> list:
        """Bodies moved at a prescribed velocity (their work enters the energy balance)."""
        return []

    def go_until_paused(self) -> None:
        """Run until a runner stops the scene; a SIGINT/SIGTERM stops it too, and is then
        checkpointed here, between two whole steps (:func:`yade_cases.runfolder.stop_after_step`,
        :meth:`yade_cases.runfolder.Run.interrupted`)."""
        O.run()
        while O.running:
            time.sleep(0.05)
        if self.run.stop_signal and not self.run.finished:
            loading = "sample" in self.run.state
            if not loading and self.suspend:
                self.suspend()  # the partly compacted sample, for a rerun to go on from
            self.run.interrupted(resumable=loading, preparation_saved=not loading and self.suspend is not None)

    def tick(self) -> None:
        """One history row, the guards at their cadence, a snapshot when due, the finish at the target."""
        run, P = self.run, self.P
        x, n = self.x(), len(run.rows)
        row = self.row()
        if n % P["micro_every"] == 0 or x >= self.target():
            row.update(self.micro())
        else:
            row.update({k: float("nan") for k in MICRO + (("getstress_error",) if P["crosscheck"] else ())})
        row.update(self.energy.tick(started=x >= TRANSIENT * self.target()), time=float(O.time), inertial_number=self.inertial_number(row), unbalanced=utils.unbalancedForce(),
                   kinetic_energy=utils.kineticEnergy())
        whole = self.loading_steps(1.0)  # the time step cancels: the fraction of the loading's steps done
        run.record(row, "loading", x, self.target(), row["stress_ratio"], done=1 - self.loading_steps(1.0, x) / whole
                   if whole > 0 else 1.0)
        if bad := guards.servo_guard({c: row[c] for c in self.servo_columns()}, self.stress):  # every row: a row's numbers
            return run.finish(f"stopped at iteration {O.iter}, {self.kind} x = {x:.4f}: {bad}")
        if n % P["guard_every"] == 0 or x >= self.target():
            lo, hi = self.bounds()
            bad = guards.guard(lo, hi, self.D50, self.stress, self.volume(),
                               energy_error=row["energy_balance_error"] if x > 0.1 * self.target() else None)
            if bad:
                return run.finish(f"stopped at iteration {O.iter}, {self.kind} x = {x:.4f}: {bad}")
        critical = (P["stop_at_critical"] and n % P["guard_every"] == 0 and x >= P["critical_from"]
                    and x < self.target() and self.critical_now())
        if x >= run.state["x_next"] - 1e-12 or critical:
            run.state["x_next"] += self.target() / P["snapshots"]
            run.snapshot(self.volume(), walls=self.walls())
        if x >= self.target() or critical:
            self.finish()

    def critical_now(self) -> bool:
        """Whether the history so far ends at the critical state (:func:`analysis.strength.critical_state`)
        over its window and over twice that window: a stretch of small slopes that is one
        fluctuation of a small sample (the stress ratio of 200 discs swings by 0.1 with a period
        of 2-3 % strain) must not end the loading."""
        rows = self.run.rows
        hist = {k: np.array([r[k] for r in rows], float) for k in ("x", "stress_ratio", "eps_v", "dilation", "volume") if k in rows[0]}
        v, crit = strength.volume_column(hist, self.kind), strength.criterion_of(self.P, self.kind)
        return all(strength.critical_state(hist["x"], hist["stress_ratio"], v, self.kind,
                                           **{**crit, "span": k * crit["span"]})["critical_reached"] for k in (1, 2))

    def micro(self) -> dict:
        """The Love-Weber stress of the sample (centroid branches, compression positive) and the
        coordination (and, with ``crosscheck``, our body-branch sum against YADE's getStress)."""
        pairs = set()
        lw = -measure.love_weber(self.volume(), branch="centroid", pairs=pairs)
        out = {"sxx": lw[0, 0], "syy": lw[1, 1], "szz": lw[2, 2], "sxy": lw[0, 1], "sxz": lw[0, 2],
               "coordination": measure.coordination(len(self.run.state["sample"]["ids"]), pairs)}
        if self.P["crosscheck"]:
            out["getstress_error"] = float(np.max(np.abs(measure.love_weber(self.volume(), branch="body")
                                                         - np.array(utils.getStress(self.volume()))))) / self.stress
        return out

    def inertial_number(self, row: dict) -> float:
        raise NotImplementedError

    def finish(self) -> None:
        """The one summary writer: peak, critical state and dilation of the generic columns, the
        servo's error after the transient, overlaps, energy, cost; then the run's end."""
        rows, P = self.run.rows, self.P
        col = lambda k: np.array([r[k] for r in rows], float)  # noqa: E731
        hist = {k: col(k) for k in rows[0]}
        summary = strength.summarise_history(hist, self.kind, **strength.criterion_of(self.P, self.kind))
        after = hist["x"] >= TRANSIENT * self.target()
        errors = np.max([np.abs(hist[c] / self.stress - 1) for c in self.servo_columns()], axis=0)
        summary.update(servo_max_error=float(np.max(errors[after])), servo_max_error_transient=float(np.max(errors)),
                       servo_p95_error=float(np.percentile(errors[after], 95)),
                       **measure.overlaps_over_d50(self.D50), inertial_number_max=float(np.nanmax(hist["inertial_number"])),
                       x_end=float(hist["x"][-1]), target=float(self.target()),
                       dt=float(O.dt), safety=P["safety"], sample_cache=self.run.state["sample"]["cache"],
                       prep_resumes=len(self.run.state["sample"].get("prep_resumed_at", [])),
                       n_particles=len(self.run.state["sample"]["ids"]), steps=O.iter - self.run.state["it0"],
                       energy_balance_error=rows[-1]["energy_balance_error"],
                       kinetic_energy_ratio_max=float(np.max(hist["kinetic_energy"]) / (self.stress * rows[0]["volume"])),
                       porosity0=self.run.state["porosity0"], **self.summary_extra())
        self.run.finish("done", summary, inputs=self.run.state["sample"]["template_paths"])

    def benchmark(self, steps: int) -> None:
        """``YADE_CASES_BENCHMARK=N``: N steps with this scene's engines and N with only YADE's (the
        ``PyRunner``s removed), alternated in halves (A B A B) in one process; print one JSON line
        of particle-steps per second for both and their ratio, and exit (after the first history row
and snapshot, untimed: a run's ten snapshots are spread over all its steps). The line also holds the
        set-up time, ``steps_needed()``, where a step's time goes (``engine_shares``: each engine's
        share of YADE's own timing, ``O.timingEnabled``, over N / 4 more steps with all engines, after
        the timed ones; our ``PyRunner``s summed as ``PyRunner``), the bodies YADE integrates (a clump
        and its members each count) and, for the cost study, the time steps YADE's examples
        would take here: half of ``PWaveTimeStep()`` and a fresh ``GlobalStiffnessTimeStepper``
        with safety 0.8 (the triax tutorial's)."""
        ours, bare = list(O.engines), [e for e in O.engines if not isinstance(e, PyRunner)]
        n = len(measure.particles())
        O.run(int(self.P["history_every"]) + 1, True)  # the loading's first row and snapshot, not timed
        spent = {"ours": 0.0, "yade_only": 0.0}
        for label, engs in (("ours", ours), ("yade_only", bare), ("ours", ours), ("yade_only", bare)):
            O.engines = engs
            t = time.perf_counter()
            O.run(steps // 2, True)
            spent[label] += time.perf_counter() - t
        done = 2 * (steps // 2)
        out = {"scene": self.name, "threads": O.numThreads, "particles": n,
               "spheres": sum(len(m) for m in measure.particles().values()), "steps": done,
               "setup_seconds": time.perf_counter() - _T0, "steps_needed": float(self.steps_needed()),
               "safety": self.P["safety"], "inertial": self.P["inertial"],
               "ours_particle_steps_per_s": n * done / spent["ours"],
               "yade_only_particle_steps_per_s": n * done / spent["yade_only"]}
        out["ratio_to_yade_only"] = out["ours_particle_steps_per_s"] / out["yade_only_particle_steps_per_s"]
        out["engine_shares"], out["bodies"] = engine_shares(ours, max(steps // 4, 1)), len(O.bodies)
        out["dt"] = float(O.dt)
        out["dt_pwave_half"] = 0.5 * float(utils.PWaveTimeStep())
        k = next(i for i, e in enumerate(bare) if isinstance(e, GlobalStiffnessTimeStepper))
        O.engines = [*bare[:k], GlobalStiffnessTimeStepper(timestepSafetyCoefficient=0.8, timeStepUpdateInterval=1),
                     *bare[k + 1:]]
        O.run(3, True)
        out["dt_gst_08"] = float(O.dt)
        print("BENCHMARK " + json.dumps(out), flush=True)
        sys.exit(0)
