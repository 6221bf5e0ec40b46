import re

import numpy as np
import pytest

from pmstiff import Design, InputError, Manipulator
from pmstiff.data import paper_tables
from pmstiff.machines.upr_pru import workspace
from pmstiff.machines.upr_pru.kinematics import helix_poses
from pmstiff.machines.upr_pru.stiffness import deformation
from pmstiff.report import paper as report

pytestmark = pytest.mark.fe          # the report has its finite-element sections (the module's report is built once)


def test_helix_tool_tip_error_below_1e_9_mm():
    t, q, err = report.helix_check(np.linspace(0, 20, 41))
    assert 1e3 * err.max() < 1e-9
    # q(t) from Eq. 4 at the start of the helix: tool tip (5, 0, 120) mm.
    _, z, b, g = helix_poses(Design.prototype(), 0.0)
    assert np.array_equal(q[0], Manipulator(Design.prototype()).inverse_kinematics(z, b, g))
    assert np.all(q[:, :2] > 0.05) and np.all(np.abs(np.diff(q, axis=0)) < 0.01)   # smooth, in mm range


def test_table3_rows_carry_model_and_paper_numbers():
    rows = report.table3_rows(Design())
    assert len(rows) == 24
    case3 = paper_tables()["table2_cases"][2]
    D = deformation(Design(), 0.6, case3["beta"], case3["gamma"], case3["wrench"])
    got = [r["ours"] for r in rows if r["case"] == 3]
    assert np.allclose(got, D * report.TO_PAPER, rtol=1e-14)
    flagged = [(r["case"], r["component"]) for r in rows if r["misprint"]]
    assert flagged == [(4, "δφ (rad)")]
    for r in rows:
        if r["err_theory"] is not None:
            assert abs(r["err_theory"]) < 1.5e-2, r


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    path, summary = report.build(out)
    return out, path.read_text(), summary


@pytest.mark.slow
def test_report_files_and_figures(built):
    out, text, summary = built
    maps = sorted(p.name for p in out.glob("fig*.png"))
    assert maps == [f"fig8{k}.png" for k in "abcdefg"] + [f"fig9{k}.png" for k in "abcd"]
    assert all((out / m).read_bytes()[:4] == b"\x89PNG" for m in maps)
    for m in maps + ["helix_actuators.png"]:
        assert f"]({m})" in text
    assert Design().digest() in text and summary[-1].endswith("report.md")


def test_report_table4_is_the_workspace_statistics(built):
    _, text, _ = built
    rows = workspace.table4(Design(), [0.45], np.full(6, 100.0))
    st = rows[0]["selected"]
    line = next(l for l in text.splitlines() if l.startswith("| 450 | selected |"))
    assert f"{st['min']:.4g} | {st['max']:.4g} | {st['mean']:.4g}" in line
    ref = paper_tables()["table4_kappa"]["450"]["selected"]
    assert line.endswith(" | ".join(f"{v:.4g}" for v in ref) + " |")


def test_report_kinematics_numbers_within_bounds(built):
    _, text, _ = built
    closure = float(re.search(r"closure residual of the Eq. 4 configuration \(m, rad\) \| 200 \| (\S+)", text)[1])
    helix = float(re.search(r"helix tool tip, FK of q\(t\) \(mm\) \| 401 \| (\S+)", text)[1])
    assert closure < 1e-10 and helix < 1e-9


def test_report_for_another_design(tmp_path):
    d = Design(l=0.7, name="long links")
    path, summary = report.build(tmp_path, d)
    text = path.read_text()
    assert "long links" in text and d.digest() in text
    assert "Table 3" not in text and "Table 4" not in text       # the paper's tables are for Table 1
    assert sorted(p.name for p in tmp_path.glob("kappa_z*.png")) == [f"kappa_z{k}.png" for k in range(1, 5)]
    g = workspace.orientation_grid(d, d.z_range[0], np.full(6, 100.0), 1.0, 40.0)
    line = next(l for l in text.splitlines() if l.startswith("| 450 |"))
    assert f"| {np.nanmin(g.kappa):.4g} | {np.nanmax(g.kappa):.4g} |" in line


def test_compliance_matrices_print_the_symmetric_part():
    from pmstiff.machines.upr_pru.stiffness import evaluate
    case = paper_tables()["table2_cases"][2]
    C = evaluate(Design(), 0.6, case["beta"], case["gamma"]).C_L
    S = report.symmetric_rounded(C)
    assert np.array_equal(S, np.swapaxes(S, -1, -2))                   # exactly symmetric
    np.testing.assert_allclose(S, C, rtol=0, atol=1e-10 * np.abs(C).max())
    small = np.abs((C + np.swapaxes(C, -1, -2)) / 2) < 1e-10 * np.abs(C).max(axis=(-2, -1), keepdims=True)
    assert small.any() and (S[small] == 0).all() and (S[~small] != 0).all()
    sec = report.compliance_section(Manipulator())
    rows = [l for l in sec.lines if re.fullmatch(r"(\s*-?\d\.\d{6}e[+-]\d\d){3}", l)]
    assert len(rows) == 12
    printed = np.array([[float(v) for v in r.split()] for r in rows]).reshape(4, 3, 3)
    assert np.array_equal(printed, np.swapaxes(printed, -1, -2))
    assert "symmetric part" in " ".join(sec.lines)


def _fake_report(folder):
    folder.mkdir()
    (folder / "report.md").write_text("# old report\n\n![old](old_fig.png)\n")
    (folder / "old_fig.png").write_bytes(b"old figure")
    (folder / "notes.txt").write_text("the user's own file")


def test_report_stopped_midway_leaves_the_previous_report(tmp_path, monkeypatch):
    out = tmp_path / "rep"
    _fake_report(out)

    def boom(manip, where):
        assert (where / "helix_actuators.png").is_file()              # written before the failure
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "design_workspace_section", boom)
    with pytest.raises(KeyboardInterrupt):
        report.build(out, Design(l=0.7, name="other"))
    assert (out / "report.md").read_text() == "# old report\n\n![old](old_fig.png)\n"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "old_fig.png", "report.md"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]      # no temporary folder left


def test_report_replaces_the_previous_report_and_only_it(tmp_path, monkeypatch):
    out = tmp_path / "rep"
    _fake_report(out)
    monkeypatch.setattr(report, "design_workspace_section", lambda manip, where: report.ReportSection("stub"))
    from pmstiff.report import checks as validate
    monkeypatch.setattr(validate, "sections", lambda *a, **k: [])
    path, summary = report.build(out, Design(l=0.7, name="other"))
    text = path.read_text()
    linked = set(re.findall(r"\]\(([^)]+)\)", text))
    assert linked == {"helix_actuators.png"} and "other" in text
    assert sorted(p.name for p in out.iterdir()) == [".pmstiff-report", "helix_actuators.png",
                                                     "notes.txt", "report.md"]
    assert (out / ".pmstiff-report").read_text().split() == ["report.md", "helix_actuators.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]
    with pytest.raises(InputError, match="found a file"):
        report.build(out / "notes.txt")


def _drawn_map(monkeypatch, grid, tmp_path):
    """Draw a κ map and keep its figure (instead of closing it) for inspection."""
    import matplotlib.pyplot as plt

    from pmstiff.io import plots
    kept = []
    monkeypatch.setattr(plt, "close", kept.append)
    plots.kappa_map(grid, tmp_path / "m.png", "t")
    (fig,) = kept
    return fig


@pytest.mark.parametrize("z, load, sing_in, sing_out, unreachable", [
    (0.60, [100, 0, 0, 0, 0, 0], ["-39.99°", "+39.99°"], "±55.62°", 162),
    (0.60, [0, 0, 0, 0, 0, 100], ["-39.99°", "+39.99°"], "±55.62°", 162),
    (0.55, [100] * 6, [], "±42.17°, ±58.12°", 0)])
def test_kappa_maps_follow_one_rule(monkeypatch, tmp_path, z, load, sing_in, sing_out, unreachable):
    from matplotlib.colors import LogNorm
    g = workspace.orientation_grid(Design(), z, np.array(load, float))
    assert int((~g.reachable).sum()) == unreachable
    fig = _drawn_map(monkeypatch, g, tmp_path)
    ax, cax = fig.axes
    assert isinstance(ax.images[0].norm, LogNorm) and "log scale" in cax.get_ylabel()
    ticks = cax.get_yticks()
    lo, hi = np.nanmin(g.kappa), np.nanmax(g.kappa)
    inside = ticks[(ticks >= lo) & (ticks <= hi)]
    mant = np.round(inside / 10.0 ** np.floor(np.log10(inside)), 6)
    assert len(inside) >= 3 and (set(mant) <= {1, 2, 5} or set(mant) <= {1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9})
    np.testing.assert_allclose(np.diff(ax.get_xticks()), 10.0)       # β, γ ticks every 10°
    np.testing.assert_allclose(np.diff(ax.get_yticks()), 10.0)
    lo_x, hi_x = ax.get_xlim()
    assert lo_x < -40.5 and hi_x > 40.5                                # border lines in view
    marks = [t.get_text() for t in ax.texts if t.get_text().endswith("°") and len(t.get_text()) < 9]
    assert marks == sing_in
    notes = " ".join(t.get_text() for t in ax.texts)
    assert f"{unreachable} of 6561 grid poses out of reach" in notes
    assert f"singular β outside the grid: {sing_out}" in notes
    assert len([p for p in ax.patches if p.get_hatch()]) == unreachable
