"""Scene parameters: typed once with their ranges, read from one table line, checked before any
work (pure Python; never imports YADE, so the checks are tested without it).

A scene declares its own :class:`Param` entries; :data:`SHARED` holds those every scene has.
:func:`read` takes the defaults, overrides them with the table line named by
``YADE_BATCH=TABLE:LINE`` (what ``yade-batch``, ``scripts/slurm-array`` and the tests set), and
refuses (:class:`ParamError`, naming the parameter, its allowed range and the fix) an unknown
name, a value of the wrong type or out of range, and a description that disagrees with the
line's own columns. Table cells are literals (numbers, quoted strings, lists), never evaluated.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

from analysis import strength
from yade_cases import table as tables

__all__ = ["Param", "ParamError", "SHARED", "critical_span", "read", "check_continues", "validate", "record", "shape_name", "check_description"]


class ParamError(ValueError):
    """A parameter that cannot be used: names it, the allowed values and the fix."""


@dataclass(frozen=True)
class Param:
    """One parameter: its default, type and allowed range.

    ``lo``/``hi`` bound a number (``open_lo``: the bound itself is excluded); ``choices`` lists the
    allowed values of a word; ``doc`` says what it is, with its unit.
    """
    default: object
    kind: type
    doc: str
    lo: float | None = None
    hi: float | None = None
    open_lo: bool = False
    choices: tuple | None = None

    def allowed(self) -> str:
        if self.choices:
            return "one of " + ", ".join(map(repr, self.choices))
        lo = "" if self.lo is None else (f"> {self.lo:g}" if self.open_lo else f">= {self.lo:g}")
        hi = "" if self.hi is None else f"<= {self.hi:g}"
        return f"a {self.kind.__name__} " + " and ".join(s for s in (lo, hi) if s)

    def check(self, name: str, value):
        """The value converted to :attr:`kind`, or :class:`ParamError`."""
        if self.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if self.kind is int and isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, self.kind) or (self.kind is not bool and isinstance(value, bool)):
            raise ParamError(f"{name} = {value!r}: must be {self.allowed()} ({self.doc})")
        if self.kind is float and not math.isfinite(value):
            raise ParamError(f"{name} = {value!r}: must be finite, {self.allowed()} ({self.doc})")
        if self.choices and value not in self.choices:
            raise ParamError(f"{name} = {value!r}: must be {self.allowed()} ({self.doc})")
        if self.lo is not None and (value < self.lo or (self.open_lo and value == self.lo)):
            raise ParamError(f"{name} = {value!r}: must be {self.allowed()} ({self.doc})")
        if self.hi is not None and value > self.hi:
            raise ParamError(f"{name} = {value!r}: must be {self.allowed()} ({self.doc})")
        return value


#: Parameters every scene has (a scene adds its geometry and loading).
SHARED = {
    "templates": Param("spheres", str, "'spheres' or clump-library .npz files/folders, comma-separated"),
    "d50": Param(1e-3, float, "median equivalent diameter (m)", 0.0, None, True),
    "spread": Param(0.2, float, "equivalent diameters uniform in d50 (1 +- spread)", 0.0, 0.9),
    "mu": Param(0.5, float, "particle friction coefficient", 0.0, 10.0),
    "state": Param("dense", str, "preparation friction: 'dense' 0, 'loose' mu", choices=("dense", "loose")),
    "young": Param(1e8, float, "contact modulus E (Pa)", 0.0, None, True),
    "density": Param(2650.0, float, "grain density (kg/m^3)", 0.0, None, True),
    "inertial": Param(1e-3, float, "inertial number of the loading", 0.0, 1.0, True),
    "damping": Param(0.2, float, "YADE's non-viscous damping of the shearing", 0.0, 0.99),
    "safety": Param(0.3, float, "GlobalStiffnessTimeStepper safety coefficient of the shearing", 0.0, 1.0, True),
    "dt_update": Param(100, int, "steps between two time-step updates", 1, 1e6),
    "rotational_inertia": Param(1.0, float, "factor on every particle's moments of inertia during the shearing (1: "
                                            "its own; a knob of the paired numerical study)", 0.0, 100.0, True),
    "prep_safety": Param(0.0, float, "the preparation's time-step safety (0: the shearing's)", 0.0, 1.0),
    "prep_damping": Param(-1.0, float, "the preparation's damping (< 0: the shearing's)", -1.0, 0.99),
    "stress_damping": Param(0.25, float, "TriaxialStressController stressDamping of the stress servo", 0.0, 0.99),
    "prep_max_iterations": Param(2_000_000, int, "steps the preparation may take", 1, 1e9),
    "max_steps": Param(50_000_000, int, "steps the shearing may take (refused above)", 1, 1e10),
    "snapshots": Param(10, int, "snapshots at equal increments of the loading", 1, 1000),
    "history_every": Param(200, int, "steps between two history rows", 1, 1e6),
    "micro_every": Param(10, int, "history rows between two rows with the Love-Weber stress and coordination", 1, 1e6),
    "guard_every": Param(5, int, "history rows between two checks of the guards", 1, 1e6),
    "wall_stiffness": Param(1.0, float, "walls' E over the grains'", 0.0, 1e6, True),
    "seed": Param(1, int, "seed of the sample's random cloud", 0, 2 ** 32 - 1),
    "stop_at_critical": Param(1, int, "1: end the loading once the critical-state criterion of analysis.strength "
                                      "holds (checked with the guards); 0: always load to the target", 0, 1),
    "critical_from": Param(0.1, float, "loading variable (strain, or displacement / L) before which the loading "
                                       "never stops at the critical state", 0.0, 10.0),
    "critical_ratio_rate": Param(0.1, float, "largest |d stress ratio / dx| at critical state", 0.0, None, True),
    "critical_dilatancy_deg": Param(1.0, float, "largest dilatancy angle at critical state (degrees)", 0.0, 45.0, True),
    "crosscheck": Param(0, int, "1: history also compares our Love-Weber sum with getStress", 0, 1),
}


def critical_span(kind: str) -> dict:
    """The ``critical_span`` entry of a scene's :attr:`SPEC`: its default is the criterion window
    of the scene's kind (:data:`analysis.strength.CRITICAL_SPAN`)."""
    return {"critical_span": Param(strength.CRITICAL_SPAN[kind], float, "window of the critical-state criterion "
                                   "(loading variable)", 0.0, 1.0, True)}


def read(scene: str, spec: dict, environ=None) -> dict:
    """The scene's parameters: defaults of ``spec`` overridden by the table line of
    ``YADE_BATCH`` (when set), validated (:func:`validate`). Adds ``description`` (the table's, or
    ``single``), ``table`` (the table's stem, or ``single``) and, only when the line has one,
    ``continues`` (:func:`check_continues`)."""
    env = os.environ if environ is None else environ
    batch = env.get("YADE_BATCH", "")
    given, table, description, continued = {}, "single", "single", None
    if batch:
        try:
            path, line = tables.batch_line(batch)
            given = tables.read_line(path, line)
        except tables.TableError as err:
            raise ParamError(str(err)) from None
        description = str(given.pop("description", f"line{line}"))
        table = path.stem
        if "continues" in given:
            continued = check_continues(given.pop("continues"), path)
    values = validate(spec, given, scene)
    check_description(description, values, scene)
    return {**values, "description": description, "table": table} | ({"continues": continued} if continued else {})


def check_continues(value, table: Path) -> str:
    """The ``continues`` column of a line of ``table``: the stem of another table beside it, whose
    finished run of the same description (in the same scene) this line takes on to a longer loading
    (:func:`yade_cases.runfolder.extends`); :class:`ParamError` unless such a table exists."""
    if not isinstance(value, str) or not value or not (table.parent / f"{value}.table").is_file() or value == table.stem:
        raise ParamError(f"continues = {value!r}: must name another table beside {table.name} (a file "
                         f"{table.parent / f'{value}.table'}), whose finished run of this line's description the line "
                         "takes on to a longer loading; or leave the column out")
    return value


def validate(spec: dict, given: dict, scene: str = "scene") -> dict:
    """Defaults of ``spec`` (name -> :class:`Param`) overridden by ``given``, each value checked;
    an unknown name is refused, naming the known ones."""
    unknown = sorted(set(given) - set(spec))
    if unknown:
        raise ParamError(f"{scene}: unknown parameter(s) {unknown}; known: {', '.join(sorted(spec))}")
    return {k: p.check(k, given.get(k, p.default)) for k, p in spec.items()}


def confining_stress(values: dict) -> float:
    """The confining (or normal) stress of a scene's parameters (Pa): ``sigma3`` or ``sigma_n``."""
    return float(values["sigma3"] if "sigma3" in values else values["sigma_n"])


def shape_name(templates: str) -> str:
    """A readable name of the particles: ``spheres``, a library file's stem, a folder's name, or
    the stems joined by ``+``."""
    if templates == "spheres":
        return "spheres"
    return "+".join(Path(p.rstrip("/")).stem for p in templates.split(","))


#: Shape words a description may contain; each must then be part of the line's shape name.
SHAPE_WORDS = ("circular", "elongated1", "elongated2", "elongated3", "elongated4", "elongated5", "rhombus",
               "triangular", "spheres", "sea", "river")
_STRESS = re.compile(r"(?<![A-Za-z0-9.])(\d+(?:\.\d+)?)(Pa|kPa|MPa)(?![A-Za-z])")
_SEED = re.compile(r"(?:^|[_-])seed(\d+)(?:$|[_-])")


def check_description(description: str, values: dict, scene: str = "scene") -> None:
    """Refuse a description that disagrees with its own line: a stress in it (``1600kPa``,
    ``1.6MPa``) must be the line's confining stress, ``seedK`` its seed, and in a description
    that names a stress (the study tables' ``SHAPE_STRESS`` form) a shape word
    (:data:`SHAPE_WORDS`) must be part of its shape name."""
    if not {"sigma3", "sigma_n"} & set(values):  # not a loading scene (e.g. a check of the contact law)
        return
    stress = confining_stress(values)
    stresses = _STRESS.findall(description)
    for num, unit in stresses:
        said = float(num) * {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6}[unit]
        if abs(said - stress) > 1e-6 * stress:
            raise ParamError(f"description {description!r} says {num}{unit} but the line's confining stress is "
                             f"{stress:g} Pa; correct the description or the stress column")
    for k in _SEED.findall(description):
        if int(k) != values["seed"]:
            raise ParamError(f"description {description!r} says seed{k} but the line's seed is {values['seed']}")
    shape = shape_name(values["templates"])
    for word in re.split(r"[_\-+=.]", description):
        if stresses and word in SHAPE_WORDS and word not in shape:
            raise ParamError(f"description {description!r} names the shape {word!r} but the line's templates are "
                             f"{values['templates']!r} ({shape}); correct the description or the templates column")


def record(scene: str, kind: str, values: dict) -> dict:
    """What every run folder says of itself (``params.json`` and ``summary.json``): the scene,
    its loading kind, the confining stress in Pa, the shape name and the seed."""
    return {"scene": scene, "kind": kind, "confining_stress_pa": confining_stress(values),
            "shape": shape_name(values["templates"]), "seed": values["seed"]}
