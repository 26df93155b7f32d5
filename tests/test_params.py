"""Scene parameters (yade_cases/params.py, pure Python): typed defaults, ranges, unknown names,
table cells as literals, safe descriptions and descriptions that agree with their line."""
import pytest

from yade_cases import params
from yade_cases.params import Param, ParamError

SPEC = {**params.SHARED, "n": Param(400, int, "particles", 16, 1e6), "dim": Param(2, int, "dimension", choices=(2, 3)),
        "sigma3": Param(100e3, float, "confining stress (Pa)", 0.0, None, True),
        "strain": Param(0.3, float, "axial strain", 0.0, 0.6, True)}


def table(tmp_path, header, *lines):
    p = tmp_path / "t.table"
    p.write_text("\n".join([header, *lines]) + "\n")
    return p


def read(tmp_path, header, line, physical=2):
    p = table(tmp_path, header, line)
    return params.read("biaxial", SPEC, {"YADE_BATCH": f"{p}:{physical}"})


def test_defaults_and_a_table_line_of_literals(tmp_path):
    got = read(tmp_path, "description templates sigma3 n", "rhombus_1600kPa 'results/clumps/library_2d/seed2_rhombus.npz' 1.6e6 400")
    assert got["sigma3"] == 1.6e6 and got["n"] == 400 and got["mu"] == 0.5 and got["description"] == "rhombus_1600kPa"
    assert got["table"] == "t" and params.read("biaxial", SPEC, {})["description"] == "single"
    rec = params.record("biaxial", "biaxial", got)
    assert rec == {"scene": "biaxial", "kind": "biaxial", "confining_stress_pa": 1.6e6, "shape": "seed2_rhombus", "seed": 1}


@pytest.mark.parametrize("column, cell, words", [
    ("mu", "-1", "mu = -1.0: must be a float >= 0"), ("n", "1", "n = 1: must be a int >= 16"),
    ("strain", "1.5", "strain = 1.5: must be a float > 0 and <= 0.6"), ("strain", "-0.02", "strain = -0.02: must be a float > 0"),
    ("sigma3", "0", "sigma3 = 0.0: must be a float > 0"), ("n", "0", "n = 0"), ("dim", "4", "one of 2, 3"),
    ("snapshots", "0", "snapshots = 0"), ("inertial", "0", "inertial = 0.0"), ("safety", "0", "safety = 0.0"),
    ("safety", "3.0", "<= 1"), ("n", "2.5", "n = 2.5: must be a int"), ("state", "'medium'", "one of 'dense', 'loose'"),
    ("young", "nan", "not a literal"), ("sigma3", "'1e5'", "must be a float")])
def test_every_out_of_range_or_mistyped_value_is_refused_naming_it_and_the_range(tmp_path, column, cell, words):
    with pytest.raises(ParamError) as err:
        read(tmp_path, f"description {column}", f"case {cell}")
    assert words in str(err.value)


def test_unknown_names_and_cells_that_are_code_are_refused(tmp_path):
    with pytest.raises(ParamError, match="unknown parameter"):
        read(tmp_path, "description sigma_three", "case 1e5")
    marker = tmp_path / "ran"
    with pytest.raises(ParamError, match="not a literal"):
        read(tmp_path, "description sigma3", f"case __import__('os').system('touch\\x20{marker}')")
    assert not marker.exists()


@pytest.mark.parametrize("description", ["../../x", "a/b", "..", "x..y"])
def test_a_description_that_is_not_a_safe_folder_name_is_refused(tmp_path, description):
    with pytest.raises(ParamError, match="not a safe run-folder name"):
        read(tmp_path, "description sigma3", f"{description} 1e5")


@pytest.mark.parametrize("description, cells, fault", [
    ("rhombus_1600kPa", "'results/clumps/library_2d/seed2_rhombus.npz' 1e5 1", "says 1600kPa"),
    ("circular_1600kPa", "'results/clumps/library_2d/seed2_rhombus.npz' 1.6e6 1", "names the shape 'circular'"),
    ("rhombus_1.6MPa_seed2", "'results/clumps/library_2d/seed2_rhombus.npz' 1.6e6 3", "says seed2")])
def test_a_description_that_disagrees_with_its_own_columns_is_refused(tmp_path, description, cells, fault):
    with pytest.raises(ParamError, match=fault):
        read(tmp_path, "description templates sigma3 seed", f"{description} {cells}")
    ok = read(tmp_path, "description templates sigma3 seed", "rhombus_1.6MPa_seed3 'results/clumps/library_2d/seed2_rhombus.npz' 1.6e6 3")
    assert ok["seed"] == 3


def test_a_continues_column_names_another_table_beside_the_line_s_own(tmp_path):
    """``continues`` takes a finished run of another table on to a longer loading
    (yade_cases/runfolder.take_over); it is kept only when given, so no other line's parameters change."""
    (tmp_path / "short.table").write_text("description strain\nrun 0.4\n")
    got = read(tmp_path, "description strain continues", "run 0.6 'short'")
    assert got["continues"] == "short" and got["strain"] == 0.6
    assert "continues" not in read(tmp_path, "description strain", "run 0.6")
    for cell, words in (("'long'", "a file"), ("'t'", "another table"), ("1", "continues = 1")):
        with pytest.raises(ParamError) as err:
            read(tmp_path, "description strain continues", f"run 0.6 {cell}")
        assert words in str(err.value) and "leave the column out" in str(err.value)


def test_the_rotational_inertia_knob_acts_on_the_shearing_only():
    """The paired study's rotational_inertia lines of one seed differ in that parameter alone (that
    they share one prepared sample, analysis.numerics checks from their run folders)."""
    from studies import convergence
    rows = convergence.paired_cases(["rotational_inertia"])
    assert sorted({r["setting"] for r in rows}) == [0.5, 1.0, 2.0] and len(rows) == 12
    assert {r["shape"] for r in rows} == {"elongated2"} and {r["line"]["inertial"] for r in rows} == {2e-4}
    by_seed = {}
    for r in rows:
        line = {k: v for k, v in r["line"].items() if k != "rotational_inertia"}
        by_seed.setdefault(r["line"]["seed"], []).append(line)
    assert all(all(x == lines[0] for x in lines) for lines in by_seed.values())
    assert [r["base"] for r in rows if r["setting"] == 1.0] == [True] * 4
