"""The generic FE models (pmstiff.fea.linear, fea_generic_nonlinear) against the generic engine
on every gallery machine and its variants, the corotational load sweep, and the CLI."""

import numpy as np
import pytest

from tests.support import require_module

pytestmark = pytest.mark.fe

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"


def ops():
    return require_module("openseespy.opensees", HINT)


# -- against the generic engine on every gallery machine and the variants -----------------------

def _jobs():
    from pmstiff.machines import gallery
    from pmstiff.report.gallery_checks import VARIANTS
    return [(n, None) for n in gallery.names()] + [(n, k) for k, ns in VARIANTS.items() for n in ns]


@pytest.mark.parametrize("name,kind", _jobs())
def test_fe_matches_engine(name, kind):
    ops()
    from pmstiff.report.gallery_checks import compare, variant
    mech = variant(name, kind)
    row = compare(mech, count=2, seed=3)
    print(f"{name} ({kind or 'gallery'}): FE vs engine {row['error']:.2e} at {row['poses']} poses")
    assert row["error"] <= 1e-4
    assert np.all(np.abs(row["engine"]).max(axis=1) > 0)
    if kind is not None:
        # the variant really changes the machine: the plain description deforms otherwise
        from pmstiff.report.gallery_checks import random_configurations
        q = random_configurations(mech, 1, seed=3)[0]
        w = np.array([50.0, -20.0, 80.0, 5.0, 8.0, -3.0])
        plain = variant(name).deformation(q, w)
        assert np.linalg.norm(mech.deformation(q, w) - plain) > 0.01 * np.linalg.norm(plain)


def test_mechanism_dispatch_batch_and_scalar():
    ops()
    from pmstiff import fea
    from pmstiff.report.gallery_checks import random_configurations, variant
    mech = variant("3-rps")
    qs = np.array(random_configurations(mech, 2, seed=1))
    w = np.array([[10.0, 20.0, -30.0, 1.0, 2.0, 3.0], [-5.0, 0.0, 40.0, 0.0, -2.0, 1.0]])
    D = fea.deformation(mech, qs, w)
    assert D.shape == (2, 6)
    np.testing.assert_allclose(fea.deformation(mech, qs[1], w[1]), D[1], rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(D, mech.deformation(qs, w), rtol=1e-4, atol=1e-4 * np.abs(D).max())
    with pytest.raises(Exception, match="expected"):
        fea.deformation(mech, qs[0][:-1], w[0])


def test_corotational_linear_limit_and_sweep():
    ops()
    from pmstiff.fea import relative_errors
    from pmstiff.fea.corotational import deformation_path
    from pmstiff.fea.linear import spec_of
    from pmstiff.report.gallery_checks import variant
    mech = variant("3-rps")
    q = mech.home
    w = np.array([300.0, -100.0, 800.0, 40.0, 60.0, -20.0])
    small = deformation_path(spec_of(mech), q, 1e-6 * w, (1.0,))
    err = max(relative_errors(small["D"][0] / 1e-6, mech.deformation(q, w), length=mech.length_scale))
    print(f"3-RPS corotational FE in the linear limit vs engine: {err:.2e}")
    assert err < 3e-4                             # stiff/soft factors 1e5/1e-5


@pytest.mark.parametrize("name", [n for n, k in _jobs() if k is None])
def test_corotational_sweep_every_machine(name):
    """The load sweep runs for any machine; at a linear deflection of 1 % of the machine's size
    the linear model is 1–10 % off, and the error grows linearly with the load."""
    ops()
    from pmstiff.report.gallery_checks import nonlinear_study, variant
    st = nonlinear_study(variant(name), factors=(0.1, 1.0))
    print(f"{name}: linear-model error {100 * st['err_max'][1]:.2f} % at 1 % deflection")
    assert st["converged"]
    ratio = st["err_max"][1] / st["err_max"][0]
    assert 7 < ratio < 13, ratio
    assert 0.005 < st["err_max"][1] < 0.15


def test_validate_cli_machine(capsys):
    ops()
    from pmstiff.cli.entry import main
    assert main(["validate", "--fea", "--machine", "3-prs", "--poses", "1"]) == 0
    out = capsys.readouterr().out
    assert "| 3-prs | gallery | 1 |" in out and "penalty error c" in out


def test_missing_openseespy_gallery_section_and_cli(monkeypatch, capsys):
    import sys

    from pmstiff.cli.entry import main
    from pmstiff.report.gallery_checks import gallery_section
    monkeypatch.setitem(sys.modules, "openseespy.opensees", None)
    monkeypatch.setitem(sys.modules, "openseespy", None)
    sec = gallery_section()
    assert "skipped" in sec.title and "pip install 'pmstiff[fea]'" in sec.summary[0]
    assert main(["validate", "--machine", "delta"]) == 2
    assert capsys.readouterr().err.startswith("pmstiff: error: the FE checks need openseespy")


def test_validate_cli_machine_errors(capsys):
    ops()
    from pmstiff.cli.entry import main
    assert main(["validate", "--machine", "3-prs", "--design", "x.toml"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pmstiff: error: --design x.toml with --machine 3-prs") and err.count("\n") == 1
    assert main(["validate", "--machine", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pmstiff: error: machine 'nosuch': expected a gallery id")


def test_validate_cli_description_file(tmp_path, capsys):
    """--machine takes a description file too (here the gallery's 3-RPS written out)."""
    ops()
    from pmstiff.cli.entry import main
    from pmstiff.machines import gallery
    gallery.write("3-rps", tmp_path)
    assert main(["validate", "--machine", str(tmp_path / "3-rps.yaml"), "--poses", "1"]) == 0
    out = capsys.readouterr().out
    assert "| 3-RPS | description file | 1 |" in out


def test_random_configurations_without_task_coordinates():
    """A description without `task`: the configurations come from moved actuators."""
    import yaml

    from pmstiff.core.mechanism import Mechanism
    from pmstiff.machines import gallery
    from pmstiff.report.gallery_checks import random_configurations
    urdf_text, yaml_text = gallery.files("3-rps")
    doc = yaml.safe_load(yaml_text)
    del doc["task"]
    mech = Mechanism.from_texts(urdf_text, yaml.safe_dump(doc))
    qs = random_configurations(mech, 2, seed=4)
    moved = [np.abs(mech.actuator_values(q) - mech.actuator_values(mech.home)).max() for q in qs]
    assert all(0 < m <= 0.03 for m in moved)
    assert all(mech.closure_residual(q) < 1e-9 for q in qs)


def test_upr_pru_calls_agree():
    """fea.deformation(design, z, β, γ, W), (manipulator, ...) and (mechanism, q, W) are one model."""
    ops()
    from pmstiff import Design, InputError, fea
    from pmstiff.machines.upr_pru.model import Manipulator
    man = Manipulator(Design())
    w = np.array([100.0, -50.0, 200.0, 10.0, 20.0, -5.0])
    a = fea.deformation(Design(), 0.6, 0.2, 0.1, w)
    with pytest.warns(DeprecationWarning, match=r"use manip\.design"):      # 0.3's Manipulator still works
        b = fea.deformation(man, 0.6, 0.2, 0.1, w)
    c = fea.deformation(man.mechanism, man.configuration(0.6, 0.2, 0.1), w, elements=8)
    np.testing.assert_allclose(b, a, rtol=1e-12)
    np.testing.assert_allclose(c, a, rtol=1e-9, atol=1e-15)
    with pytest.raises(InputError, match="expected a pmstiff.Design or a pmstiff.Manipulator"):
        fea.deformation("2upr2pru", 0.6, 0.2, 0.1, w)


def test_fe_compliance_matrix_matches_engine():
    """C_M column by column from six FE solves: symmetric (Maxwell–Betti) and the engine's."""
    ops()
    from pmstiff.fea.linear import compliance_spec, spec_of
    from pmstiff.report.gallery_checks import random_configurations, variant
    mech = variant("exechon", "compliant")
    q = random_configurations(mech, 1, seed=2)[0]
    C = compliance_spec(spec_of(mech), q)
    L = mech.length_scale
    S = np.diag([1, 1, 1, L, L, L])                 # balance m/N against rad/(N·m)
    Cb, Ce = S @ C @ S, S @ mech.compliance(q) @ S
    assert np.abs(Cb - Cb.T).max() < 1e-5 * np.abs(Cb).max()
    assert np.abs(Cb - Ce).max() < 1e-5 * np.abs(Ce).max()
