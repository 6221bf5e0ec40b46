"""What a new user hit in a trial (issue 16, section 4): one test per item."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pmstiff import gallery
from pmstiff.cli import main
from pmstiff.errors import InputError, PmStiffError
from tests.support import requires_opensees

ROOT = Path(__file__).resolve().parents[2]
W = np.array([0.0, 0.0, -1000.0, 0.0, 0.0, 0.0])
WRENCH = ",".join(f"{v:g}" for v in W)


@pytest.mark.parametrize("machine, table, extra", [
    ("3-rps", "d = 0.03", ["--z", "600", "--step", "10", "--limit", "10"]),
    ("delta", "d_rod = 0.04", ["--z=-1000", "--step", "100", "--limit", "100"]),
])
def test_sweep_designs_with_a_name_label_the_design(tmp_path, capsys, machine, table, extra):
    pytest.importorskip("xarray")
    import xarray as xr

    from pmstiff.explore import sweep
    from pmstiff.explore.gallery_sweep import gallery_evaluator
    designs = tmp_path / "d.toml"
    designs.write_text(f'[[design]]\nname = "thin"\n{table}\n\n[[design]]\nname = "default"\n')
    out = tmp_path / "s.nc"
    assert main(["sweep", "--machine", machine, "--designs", str(designs), "--out", str(out),
                 *extra, "--wrench", WRENCH, "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "design 0 'thin'" in printed and "design 1 'default'" in printed
    got = xr.open_dataset(out)
    assert list(got.name.values) == ["thin", "default"]
    key, value = table.split(" = ")
    grid = ({"step_deg": 10.0, "limit_deg": 10.0} if machine == "3-rps" else {"step_m": 0.1, "limit_m": 0.1})
    z = [0.6] if machine == "3-rps" else [-1.0]
    ref = sweep([gallery.params(machine, **{key: float(value)}), gallery.params(machine)], z, W, **grid,
                evaluator=gallery_evaluator(machine))
    np.testing.assert_array_equal(got.kappa.values, ref.kappa.values)
    assert list(got.digest.values) == list(ref.digest.values)          # the label is not a parameter


def test_gallery_params_refuses_name_as_an_input_error():
    with pytest.raises(InputError, match="unknown parameter 'name'"):
        gallery.params("3-rps", name="x")


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def test_view_html_and_gallery_files_are_written_0644_like_every_output(tmp_path, umask_022):
    page = tmp_path / "v.html"
    assert main(["view", "--machine", "3-rps", "--task", "z=600,rx=5,ry=10", "--wrench", WRENCH,
                 "--html", str(page)]) == 0
    fig = tmp_path / "m.csv"
    assert main(["map", "--machine", "3-rps", "--task", "z=600,rx=0,ry=0", "--axes", "rx,ry", "--limit", "4",
                 "--step", "4", "--wrench", WRENCH, "--out", str(fig)]) == 0
    urdf_path, yaml_path = gallery.write("delta", tmp_path / "delta")
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in (page, fig, urdf_path, yaml_path)}
    assert modes == {p: 0o644 for p in modes}, {k: oct(v) for k, v in modes.items()}


def _numeric_strings(node, path=""):
    """Strings in a YAML tree that read as numbers: PyYAML left them strings (YAML 1.1 floats)."""
    if isinstance(node, dict):
        return [s for k, v in node.items() for s in _numeric_strings(v, f"{path}.{k}")]
    if isinstance(node, list):
        return [s for i, v in enumerate(node) for s in _numeric_strings(v, f"{path}[{i}]")]
    if isinstance(node, str):
        try:
            float(node)
        except ValueError:
            return []
        return [f"{path} = {node!r}"]
    return []


def test_docs_yaml_numbers_are_floats_to_pyyaml_and_the_note_says_how():
    import re

    import yaml
    bad = []
    for doc in sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]:
        for block in re.findall(r"```yaml\n(.*?)```", doc.read_text(encoding="utf-8"), re.S):
            bad += [f"{doc.name}: {s}" for s in _numeric_strings(yaml.safe_load(block))]
    for example in sorted((ROOT / "docs" / "examples").glob("*.yaml")):
        bad += [f"{example.name}: {s}" for s in _numeric_strings(yaml.safe_load(example.read_text()))]
    assert bad == []
    note = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    assert yaml.safe_load("E: 210.0e9")["E"] == "210.0e9" and yaml.safe_load("E: 2.1e+11")["E"] == 2.1e11
    assert "`2.1e+11`" in note and "write floats with a dot, `210.0e9`" not in note


def test_error_messages_echo_numbers_as_numbers(tmp_path):
    from pmstiff.core.description import elastic_spec
    with pytest.raises(InputError) as err:
        elastic_spec._joint_stiffness({"stiffness": ["2.0e8", "2.0e8", "2.0e8", "1.0e6", "1.0e6"]}, "m.yaml: j")
    assert "[200000000.0, 200000000.0, 200000000.0, 1000000.0, 1000000.0]" in str(err.value)
    assert "'2.0e8'" not in str(err.value)
    from pmstiff.core.elasticity.elastic import positive
    with pytest.raises(InputError, match=r"got -200000000\.0; expected a finite positive"):
        positive("-2.0e8", "m.yaml: actuators.p")


def _deform_json(argv, capsys):
    assert main(["deform", *argv, "--wrench", WRENCH, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_deform_json_has_one_schema_for_every_machine_with_the_digest_of_both_files(tmp_path, capsys):
    import hashlib
    paper = _deform_json(["--z", "600", "--beta", "10", "--gamma", "5"], capsys)
    urdf_path, yaml_path = gallery.write("3-rps", tmp_path / "rps")
    rps = _deform_json(["--machine", str(yaml_path), "--task", "z=650,rx=5,ry=-3"], capsys)
    gal = _deform_json(["--machine", "3-rps", "--task", "z=650,rx=5,ry=-3"], capsys)
    assert set(paper) == set(rps) == set(gal) and paper["schema"] == rps["schema"] == "pmstiff.deform/1"
    for doc in (paper, rps, gal):
        assert np.shape(doc["K_M"]["matrix"]) == np.shape(doc["C_M"]["matrix"]) == (6, 6)
        assert doc["K_M"]["block_units"] == [["N/mm", "N/rad"], ["N·m/mm", "N·m/rad"]]
        np.testing.assert_allclose(np.array(doc["C_M"]["matrix"]) @ np.array(doc["K_M"]["matrix"]), np.eye(6),
                                   atol=1e-9)
    # The digest names both files: recomputed here from the bytes on disk, and it changes with either.
    def ref(u: bytes, y: bytes) -> str:
        return hashlib.sha256(len(u).to_bytes(8, "little") + u + len(y).to_bytes(8, "little") + y).hexdigest()[:12]
    assert rps["description"]["digest"] == ref(urdf_path.read_bytes(), yaml_path.read_bytes())
    assert rps["description"]["digest"] == gal["description"]["digest"]      # the same two texts
    assert (rps["description"]["urdf"], rps["description"]["yaml"]) == (str(urdf_path), str(yaml_path))
    from pmstiff.machines.upr_pru import urdf
    u, y = urdf.generate(pmstiff_design())
    assert paper["description"]["digest"] == ref(u.encode(), y.encode()) and paper["design"]["digest"]
    yaml_path.write_text(yaml_path.read_text() + "\n# a comment\n")
    again = _deform_json(["--machine", str(yaml_path), "--task", "z=650,rx=5,ry=-3"], capsys)
    assert again["description"]["digest"] != rps["description"]["digest"]
    assert again["kappa_per_J"] == rps["kappa_per_J"]


def pmstiff_design():
    from pmstiff import Design
    return Design()


def test_docs_state_their_closed_forms_without_citing_spec():
    for name in ("format.md", "gallery.md"):
        text = (ROOT / "docs" / name).read_text(encoding="utf-8")
        assert "SPEC" not in text, name
        assert "1/(L³/(3·E·I) + L/(k·G·A))" in text and "E·A/L" in text, name


def test_validate_of_one_file_has_no_gallery_variants_text():
    from pmstiff.report.gallery_checks import gallery_lines
    row = {"machine": "m", "variant": None, "label": "description file", "poses": 3, "error": 1e-9,
           "penalty_coefficient": 1.0, "time_engine": 1e-3, "time_fe": 1e-3}
    assert not [line for line in gallery_lines([row])[0] if "Variants" in line or "stepped" in line]
    with_variant = gallery_lines([row, dict(row, variant="stepped", label=None)])[0]
    assert sum("Variants: *stepped*" in line for line in with_variant) == 1


@pytest.fixture
def figures(monkeypatch):
    """The matplotlib figures saved during the test, drawn, as they were when saved."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    saved, real = [], Figure.savefig

    def keep(self, *args, **kwargs):
        real(self, *args, **kwargs)
        saved.append(self)
    monkeypatch.setattr(Figure, "savefig", keep)
    return saved


def _renderer(fig):
    """The figure drawn again on an Agg canvas (pyplot detached it when it closed the figure)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _overlap(a, b) -> float:
    """Area of the intersection of two display boxes (pixels²)."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(w, 0.0) * max(h, 0.0)


@pytest.mark.parametrize("z, limit, out_of_reach", [(0.75, 40.0, True), (0.5, 10.0, False)])
def test_kappa_map_legend_is_off_the_data_and_lists_only_what_is_drawn(tmp_path, figures, z, limit, out_of_reach):
    from pmstiff import Design
    from pmstiff.io.plots import kappa_map
    from pmstiff.machines.upr_pru import workspace
    grid = workspace.orientation_grid(Design(), z, np.full(6, 100.0), 5.0, limit)
    assert bool((~grid.reachable).any()) == out_of_reach
    kappa_map(grid, tmp_path / "k.png")
    (fig,) = figures
    ax = fig.axes[0]
    renderer = _renderer(fig)
    legend = ax.get_legend()
    labels = [t.get_text() for t in legend.get_texts()] if legend else []
    assert ("out of reach" in labels) == out_of_reach
    if legend is not None:
        assert _overlap(legend.get_window_extent(renderer), ax.get_window_extent(renderer)) == 0.0


def test_machine_map_title_with_two_task_coordinates_does_not_end_in_a_comma(tmp_path, figures):
    from pmstiff.io.plots import task_kappa_map
    a = b = np.array([-0.01, 0.0, 0.01])
    kappa = 1.0 + np.add.outer(a, b) ** 2
    task_kappa_map("planar 2-dof", ("x", "y"), a, b, kappa, {"x": 0.0, "y": 0.0}, W, tmp_path / "p.png")
    assert figures[0].axes[0].get_title().splitlines()[0] == "planar 2-dof: κ"
    assert main(["map", "--machine", "delta", "--task", "x=0,y=0,z=-1000", "--axes", "x,y", "--limit", "100",
                 "--step", "100", "--wrench", WRENCH, "--out", str(tmp_path / "d.png")]) == 0
    assert figures[1].axes[0].get_title().splitlines()[0].endswith(": κ, z = -1000 mm")


def test_idealisation_ratio_title_is_centred_over_the_panels(tmp_path, figures):
    import types

    from pmstiff.report import idealisation
    b = np.arange(-10.0, 11.0, 5.0)
    kappa = {v: {"g": 1.0 + np.outer(np.abs(b), np.ones(b.size)) / 10} for v in idealisation.VARIANTS}
    maps = types.SimpleNamespace(z=0.6, beta_deg=b, gamma_deg=b, loads={"g": np.full(6, 100.0)}, kappa=kappa)
    idealisation.ratio_figure(maps, tmp_path / "r.png")
    (fig,) = figures
    renderer = _renderer(fig)
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert len(panels) == 3
    left = panels[0].get_window_extent(renderer).x0
    right = panels[-1].get_window_extent(renderer).x1
    title = fig._suptitle.get_window_extent(renderer)
    assert abs((title.x0 + title.x1) / 2 - (left + right) / 2) < 1.0               # pixels
    assert title.width < right - left
    assert all(_overlap(title, ax.get_window_extent(renderer)) == 0.0 for ax in panels)


def test_load_of_a_urdf_alone_says_a_yaml_sidecar_is_needed_and_how(tmp_path):
    from pmstiff import Mechanism
    urdf_path, yaml_path = gallery.write("3-rps", tmp_path)
    with pytest.raises(InputError) as err:
        Mechanism.load(urdf_path)
    text = str(err.value)
    assert "YAML sidecar" in text and f"Mechanism.load('robot.yaml', urdf={str(urdf_path)!r})" in text
    assert f"urdf: {urdf_path.name}" in text and "not valid YAML" not in text
    assert Mechanism.load(yaml_path, urdf=urdf_path).name == Mechanism.load(yaml_path).name   # the two ways it names


def test_method_limbs_refusal_names_method_energy():
    m = gallery.build("delta")
    q = m.assemble(task=gallery.machine("delta").home_task(gallery.params("delta")))
    with pytest.raises(InputError) as err:
        m.stiffness(q, method="limbs")
    assert 'method="energy"' in str(err.value) and "Mechanism.stiffness)" not in str(err.value)
    K = m.stiffness(q, method="energy")
    assert np.allclose(K, K.T, rtol=0, atol=1e-9 * np.abs(K).max()) and np.linalg.eigvalsh(K)[0] > 0


def test_progress_bars_only_on_a_terminal_or_with_progress(tmp_path, capsys):
    argv = ["map", "--z", "600", "--wrench", "100,0,0,0,0,0", "--step", "20", "--limit", "20",
            "--method", "pinocchio", "--out", str(tmp_path / "k.csv")]
    assert main(argv) == 0
    err = capsys.readouterr().err                     # pytest's capture is not a terminal
    assert "\r" not in err and "row" not in err
    assert main(argv + ["--progress"]) == 0
    err = capsys.readouterr().err
    assert "κ map z = 600 mm (pinocchio)" in err and "3/3" in err
    from pmstiff.cli import build_parser
    for command in (["sweep", "--designs", "d.toml"], ["optimize"]):
        assert build_parser().parse_args(command + ["--progress"]).progress is True


def test_help_describes_the_general_tool(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "Elastostatic stiffness of parallel manipulators" in text and "--machine NAME|FILE.yaml" in text
    assert "of the 2UPR-2PRU parallel manipulator" not in text
    for command in ("check", "deform", "map", "view", "validate", "sweep", "report"):
        assert command in text


def test_check_prints_each_compliant_actuators_unit():
    from pmstiff.report.gallery_checks import variant
    for name, unit, joint_type in (("3-rps", "N/m", "P"), ("delta", "N·m/rad", "R")):
        mech = variant(name, "compliant")
        lines = [line for line in mech.summary().splitlines() if "compliant actuator" in line]
        assert len(lines) == len(mech.actuators) == 3
        for line, act in zip(lines, mech.actuators):
            k = mech.actuator_stiffness[act]
            assert line.strip() == f"compliant actuator {act}: k = {k:.4g} {unit}"
            shortname = mech.model.joints[mech.model.getJointId(act)].shortname()
            assert shortname.startswith("JointModelP") == (joint_type == "P")


def test_singular_beta_with_an_array_of_heights_is_an_input_error():
    from pmstiff import Design
    from pmstiff.machines.upr_pru.workspace import singular_beta
    d = Design()
    with pytest.raises(PmStiffError, match=r"z with shape \(2,\): expected one height"):
        singular_beta(d, np.array([0.6, 0.7]))
    with pytest.raises(InputError, match="expected a positive height"):
        singular_beta(d, None)
    roots = singular_beta(d, np.array(0.6))               # a 0-d array is one height
    np.testing.assert_array_equal(roots, singular_beta(d, 0.6))
    assert np.degrees(roots).round(2).tolist() == [-55.62, -39.99, 39.99, 55.62]
    # Independent (Pinocchio): a PRU limb's twist matrix loses rank at the root inside the grid.
    from pmstiff.machines.upr_pru.workspace import limb_rank_margin
    margin = limb_rank_margin(d, 0.6, np.array([roots[2] - 0.1, roots[2]]))
    assert margin.min(axis=-1)[1] < 1e-6 < margin.min(axis=-1)[0]


@requires_opensees
def test_no_opensees_farewell_on_stderr_after_python_use_of_fea():
    code = ("import numpy as np, pmstiff.fea as fea; from pmstiff import Design\n"
            "D = fea.deformation(Design(), 0.6, 0.1, 0.05, np.full(6, 100.0))\n"
            "import sys; print('dz', D[2]); print('still mine', file=sys.stderr)\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "still mine\n"                  # the program's own stderr stays, OpenSees's goes
    from pmstiff.machines.upr_pru.stiffness import deformation
    ref = deformation(__import__("pmstiff").Design(), 0.6, 0.1, 0.05, np.full(6, 100.0))
    assert float(r.stdout.split()[1]) == pytest.approx(ref[2], rel=1e-4)      # the FE ran


def test_readme_first_run_timing_is_what_a_user_sees():
    import re
    text = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    quick = text[text.index("## Quick start"):text.index("## Command line")]
    # what this session measured in fresh clones: the demo with pip's cache warm, the first run's downloads,
    # and the suite cold and warm (the issue of 0.3: the README said 5.5 min where a user saw 7 min 9 s)
    assert re.search(r"`scripts/demo` took 3\.5 min \(creating `\.venv` and installing", quick)
    assert "0.3's first run took 7 min 9 s in all" in quick
    assert re.search(r"`scripts/test` run first in a fresh clone took 5 min 35 s after its install", quick)
    assert "about a minute" not in text
    env = (ROOT / "scripts" / "_env").read_text(encoding="utf-8")
    assert "takes a minute" not in env and "compiles its kernels for 1-3 min" in env
