"""Refusals and guards of a running scene (inside YADE): a run that cannot be trusted is refused
before it starts, and one that crosses a stated limit stops with a message naming it.
"""
from __future__ import annotations

import math
import sys

import numpy as np
from yade import O, utils

from yade_cases.export import vec
from yade_cases.measure import particles

__all__ = ["LIMITS", "refuse", "check_inputs", "guard", "prep_guard", "servo_guard"]


def refuse(run, reason: str) -> None:
    """End a run before it starts: ``summary.json`` says ``refused: reason`` (exit status 4)."""
    run.finish(f"refused: {reason}")
    run.exit_code = 4
    sys.exit(4)


def check_inputs(run, young: float, stress: float, steps: float, max_steps: float) -> None:
    """Refuse, naming the limit and the fix, a contact stiffness too soft for the stress
    (E / sigma below ``LIMITS['stiffness_ratio']``: overlaps of several per cent) or a run whose
    estimated number of steps exceeds ``max_steps``."""
    ratio = young / stress
    if ratio < LIMITS["stiffness_ratio"]:
        refuse(run, f"E / sigma = {ratio:.3g} is below the limit stiffness_ratio = {LIMITS['stiffness_ratio']:g} "
                    f"(mean overlaps of about {1 / ratio:.1%} of d); raise young to at least {LIMITS['stiffness_ratio'] * stress:.3g} Pa")
    if steps > max_steps:
        refuse(run, f"the test needs about {steps:.3g} steps (time step {O.dt:.3g} s), more than max_steps = {max_steps:.3g}; "
                    "raise max_steps, coarsen the smallest members, or load faster")


#: Stated limits of a stable run; a run that crosses one stops with a message naming it.
LIMITS = {"kinetic_energy": 1e-2,  # kinetic energy / (sigma_ref * V); quasi-static runs stay near the
                                   # affine motion's I^2 (H / d)^2 / 6, about 1e-4; a blow-up grows past any bound
          "overlap": 0.05,         # largest overlap / d50 (a small member sphere overlaps more than its
                                   # size suggests: its stiffness E r is small)
          "escape": 1.0,           # a particle's centroid beyond the box by this many d50
          "stiffness_ratio": 100.0,  # smallest E / sigma accepted (refused below)
          "energy_balance": 0.1,   # largest energy balance error once 10 % of the loading is done
          "servo": 0.1}            # largest relative error of a stress-controlled boundary, every history
                                   # row of the loading: the studies' runs stay within 0.019 (their
                                   # servo_max_error); past 0.1 the test is no longer at its stress (a
                                   # lateral wall that leaves the sample at E = 1e5 sigma reads zero)


def guard(box_lo, box_hi, d50: float, sigma_ref: float, volume: float, limits=None, energy_error=None) -> str | None:
    """None if the scene is within :data:`LIMITS`, else a message naming the limit crossed
    (``energy_error``: the balance error to check, or None)."""
    lim = {**LIMITS, **(limits or {})}
    ids = list(particles())
    states = [O.bodies[p].state for p in ids]
    pv = np.array([vec(st.pos) + vec(st.vel) for st in states]).reshape(-1, 6)  # one pass: centres and velocities
    if not np.isfinite(pv).all():
        return "non-finite particle position or velocity (NaN or inf)"
    ek = utils.kineticEnergy()
    if not math.isfinite(ek) or ek > lim["kinetic_energy"] * sigma_ref * volume:
        return (f"kinetic energy {ek:.3g} J exceeds the limit kinetic_energy = {lim['kinetic_energy']:g} "
                f"x sigma x V = {lim['kinetic_energy'] * sigma_ref * volume:.3g} J")
    worst = max((i.geom.penetrationDepth for i in O.interactions if i.isReal), default=0.0) / d50
    if worst > lim["overlap"]:
        return f"overlap {worst:.3g} d50 exceeds the limit overlap = {lim['overlap']:g} d50"
    centres = pv[:, :3]
    margin = lim["escape"] * d50
    out = (centres < np.asarray(box_lo) - margin) | (centres > np.asarray(box_hi) + margin)
    if out.any():
        k = int(np.argmax(out.any(axis=1)))
        return f"particle {ids[k]} left the box (limit escape = {lim['escape']:g} d50 beyond the walls)"
    if energy_error is not None and energy_error > lim["energy_balance"]:
        return f"energy balance error {energy_error:.3g} exceeds the limit energy_balance = {lim['energy_balance']:g}"
    return None


def servo_guard(stresses: dict, goal: float, limit: float | None = None) -> str | None:
    """None while every stress-controlled boundary is within ``limit`` (default
    ``LIMITS['servo']``) of its goal, else a message naming the boundary and the limit.

    Parameters
    ----------
    stresses : dict
        History column (``sigma3``, ``sigma_n``) -> its stress now (Pa, compression positive).
    goal : float
        The stress they are held at (Pa).
    """
    limit = LIMITS["servo"] if limit is None else limit
    for name, value in stresses.items():
        err = abs(value / goal - 1) if math.isfinite(value) else math.inf
        if err > limit:
            return (f"{name} = {value:.4g} Pa is {err:.1%} off its goal {goal:.4g} Pa: the error exceeds the limit servo = {limit:g} "
                    "(the boundary no longer holds the test's stress: a contact stiffness too high for the strain "
                    "rate, or a wall that left the sample)")
    return None


#: Largest overlap / d50 while the cloud compacts: its first collisions are fast, and the refined
#: clumps' small members (stiffness E r) took 0.054 d50 in a 282-clump sea sample at E = 2e8 Pa
#: before it settled; the loading keeps LIMITS["overlap"].
PREP_OVERLAP = 0.1


def prep_guard(box_lo, box_hi, d50: float, sigma_ref: float, volume: float, max_iterations: int) -> str | None:
    """:func:`guard` during compaction (kinetic energy not bounded: the cloud is a gas at first;
    overlaps up to :data:`PREP_OVERLAP`),
    and a cap on its length (a sample that never settles); the message of a crossed limit, or None."""
    bad = guard(box_lo, box_hi, d50, sigma_ref, volume, limits={"kinetic_energy": math.inf, "overlap": PREP_OVERLAP})
    if not bad and O.iter > max_iterations:
        bad = (f"the sample did not settle within prep_max_iterations = {max_iterations} (unbalanced force "
               f"{utils.unbalancedForce():.3g}); check the time step (safety) or raise the limit")
    return bad
