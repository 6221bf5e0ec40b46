"""``pmstiff path`` on bad input: one line in the command line's words and units (mm, deg, ``--place``,
``--wrench``), exit 2 and nothing written."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff.cli.entry import main
from tests.cli.test_path_cli import MILLING

WRENCH = "300,200,-800,0,0,10"


def _path(tmp_path, wrenches: bool = False, hole: str | None = None):
    t = np.linspace(0, 1, 6)
    rows = [[f"{620 + 40 * s:.9g}", f"{4.6 * np.sin(2 * np.pi * s):.9g}", f"{4.6 * np.cos(2 * np.pi * s):.9g}"]
            + (WRENCH.split(",") if wrenches else []) for s in t]
    if hole is not None:
        rows[2][0] = hole
    f = tmp_path / "p.csv"
    header = "z,rx,ry" + (",fx,fy,fz,mx,my,mz" if wrenches else "")
    f.write_text(header + "\n" + "".join(",".join(r) + "\n" for r in rows), encoding="utf-8")
    return f


def _error(tmp_path, capsys, args) -> str:
    out = tmp_path / "r.csv"
    code = main(["path", "--machine", "3-rps", "--tool", "0,0,-120", *args, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("pmstiff: error: ") and len(err.strip().splitlines()) == 1, err
    assert not out.exists()
    return err


def test_a_nan_cell_names_its_row(tmp_path, capsys):
    err = _error(tmp_path, capsys, ["--path", str(_path(tmp_path, wrenches=True, hole="nan"))])
    assert "row 3 (path point 2), column z: got 'nan'; expected a finite number" in err


@pytest.mark.parametrize("place,words", [
    ("z=-5:5,z=-1:1", "--place 'z=-5:5,z=-1:1': z is given twice; expected each coordinate once"),
    ("q=-5:5", "--place 'q=-5:5': 'q' is not a task coordinate of 3-RPS; expected some of ['z', 'rx', 'ry']"),
    ("z=5:-5", "--place 'z=5:-5': z=5:-5 (mm): expected finite low <= high"),
    ("rx=nan:5", "--place 'rx=nan:5': rx=nan:5 (deg): expected finite low <= high"),
])
def test_place_speaks_the_command_line(tmp_path, capsys, place, words):
    err = _error(tmp_path, capsys, ["--path", str(_path(tmp_path)), "--wrench", WRENCH, "--place", place])
    assert words in err and "over[" not in err and "over:" not in err


def test_place_where_no_placement_reaches_says_so(tmp_path, capsys):
    """Every placement at ry = 90°, the gimbal lock of the 3-RPS's xyz angles (its legs reach any tilt, turned
    over past 90°: strokes are not enforced)."""
    f = tmp_path / "flat.csv"
    f.write_text("z,rx,ry\n" + "".join(f"{620 + 10 * k},0,0\n" for k in range(5)), encoding="utf-8")
    err = _error(tmp_path, capsys, ["--path", str(f), "--wrench", WRENCH, "--place", "ry=90:90"])
    assert "--place 'ry=90:90': at no placement of the grid over these offsets is every path point reachable" in err
    assert "1.57" not in err                                   # 90° not reported in rad


@pytest.mark.parametrize("change,words", [
    (("radial_depth = 5", "radial_depth = 30"), "radial_depth = 30 mm is over the diameter 20 mm; expected "
                                                "0 < radial_depth <= diameter (mm)"),
    (("diameter = 20", "diameter = -20"), "diameter = -20 mm: expected a positive length (mm)"),
    (("K_tc = 796.1", "K_tc = nan"), "K_tc = nan: expected a finite number (N/mm²)"),
])
def test_milling_speaks_the_files_units(tmp_path, capsys, change, words):
    toml = tmp_path / "cut.toml"
    toml.write_text(MILLING.replace(*change), encoding="utf-8")
    err = _error(tmp_path, capsys, ["--path", str(_path(tmp_path)), "--milling", str(toml)])
    assert words in err and " m " not in err


def test_wrenches_in_the_command_lines_words(tmp_path, capsys):
    err = _error(tmp_path, capsys, ["--path", str(_path(tmp_path))])
    assert "no wrench columns fx,fy,fz,mx,my,mz (N, N·m) in the file; expected them, or --wrench" in err
    assert "--milling FILE.toml" in err and "None" not in err
    err = _error(tmp_path, capsys, ["--path", str(_path(tmp_path, wrenches=True)), "--wrench", WRENCH])
    assert "the file has the wrench columns fx,fy,fz,mx,my,mz and --wrench was given too" in err
