import math

import pytest

from pmstiff import Design, DesignError
from pmstiff.data import paper_tables


def test_default_is_paper_table1():
    t = paper_tables()["table1_design"]
    d = Design()
    for key in ("l1", "l2", "l3", "l4", "l", "d"):
        assert getattr(d, key) == pytest.approx(t[key] / 1e3, rel=1e-15), key
    assert d.E == pytest.approx(t["E"] * 1e9)
    assert d.G == pytest.approx(t["G"] * 1e9)
    assert d.nu == t["poisson"]
    assert d.area * 1e6 == pytest.approx(t["A"], abs=0.005)          # 1963.50 mm² printed
    assert (-d.beta_limit, d.beta_limit) == pytest.approx(tuple(t["beta_range"]))
    assert (-d.gamma_limit, d.gamma_limit) == pytest.approx(tuple(t["gamma_range"]))


def test_prototype_is_helix_design():
    t = paper_tables()["helix_check"]["design"]
    p = Design.prototype()
    for key, mm in t.items():
        assert getattr(p, key) == pytest.approx(mm / 1e3, rel=1e-15), key


def test_section_properties_and_cowper():
    d = Design(d=0.02, nu=0.3)
    assert d.area == pytest.approx(math.pi * 1e-4)
    assert d.inertia == pytest.approx(math.pi * 0.02**4 / 64)
    assert d.polar_inertia == pytest.approx(2 * d.inertia)
    assert d.k_shear == pytest.approx(6 * 1.3 / (7 + 1.8))
    assert Design().k_shear == pytest.approx(0.8886, abs=5e-5)        # SPEC.md: ν = 0.33
    assert Design(shear_coefficient=0.9).k_shear == 0.9


def test_toml_round_trip(tmp_path):
    d = Design(l=0.7, d=0.04, shear_coefficient=0.85, h=0.01, name='my "arm"')
    path = tmp_path / "d.toml"
    d.to_toml(path)
    back = Design.from_toml(path)
    assert back == d
    assert back.digest() == d.digest() != Design().digest()
    partial = tmp_path / "p.toml"
    partial.write_text("l = 0.8\n")
    assert Design.from_toml(partial) == Design(l=0.8)


@pytest.mark.parametrize("field, value", [
    ("l1", 0.0), ("l2", -0.1), ("l", -1.0), ("d", 0.0), ("E", -5.0), ("G", 0.0),
    ("nu", 0.5), ("nu", 0.0), ("shear_coefficient", 1.5), ("shear_coefficient", 0.0),
    ("l3", float("nan")), ("h", float("inf")), ("l4", "big"), ("beta_limit", 2.0),
    ("z_range", (0.7, 0.5)), ("z_range", (0.5,)),
])
def test_invalid_field_names_field_and_value(field, value):
    with pytest.raises(DesignError) as err:
        Design(**{field: value})
    assert repr(field) in str(err.value)
    assert "expected" in str(err.value)


def test_bad_files(tmp_path):
    with pytest.raises(DesignError, match="does not exist"):
        Design.from_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("l1 = = 3")
    with pytest.raises(DesignError, match="not valid TOML"):
        Design.from_toml(bad)
    bad.write_text("length = 3.0\n")
    with pytest.raises(DesignError, match="unknown field.*'length'"):
        Design.from_toml(bad)
    bad.write_text("l1 = -3.0\n")
    with pytest.raises(DesignError, match="'l1' = -3.0"):
        Design.from_toml(bad)


def test_frozen():
    with pytest.raises(AttributeError):
        Design().l1 = 1.0
