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

ROOT = Path(__file__).resolve().parents[1]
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
    from pmstiff.core import elastic_spec
    with pytest.raises(InputError) as err:
        elastic_spec._joint_stiffness({"stiffness": ["2.0e8", "2.0e8", "2.0e8", "1.0e6", "1.0e6"]}, "m.yaml: j")
    assert "[200000000.0, 200000000.0, 200000000.0, 1000000.0, 1000000.0]" in str(err.value)
    assert "'2.0e8'" not in str(err.value)
    from pmstiff.core.elastic import positive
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
