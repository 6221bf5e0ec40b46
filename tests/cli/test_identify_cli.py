"""``pmstiff identify``: a CSV of synthetic measurements in, the fitted description out; errors one line, exit 2,
nothing written."""

import csv
import json

import numpy as np
import pytest

from pmstiff import InputError, design_experiment, gallery
from pmstiff.cli.entry import main
from pmstiff.core.mechanism import Mechanism
from pmstiff.identification import predict, read_records, records, with_values, write_records

ACT = "actuator:leg1_p,actuator:leg2_p,actuator:leg3_p"
TRUE = [1.2e7, 0.9e7, 1.05e7]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("identify")
    _, yaml_path = gallery.write("3-rps", d, actuator_stiffness=1.0e7)
    m = Mechanism.load(yaml_path)
    rng = np.random.default_rng(1)
    n = 12
    task = {"z": rng.uniform(0.6, 0.7, n), "rx": rng.uniform(-0.1, 0.1, n), "ry": rng.uniform(-0.1, 0.1, n)}
    w = np.zeros((n, 6))
    w[:, 2] = -3.0e4
    w[:, 3:5] = rng.uniform(-3e3, 3e3, (n, 2))
    plan = records(m, task=task, wrench=w, targets=[[0.2, 0.0, 0.0], [-0.1, 0.17, 0.0]])
    y = predict(with_values(m, ACT.split(","), TRUE), plan) + rng.normal(scale=1e-5, size=(n, 2, 3))
    write_records(d / "data.csv", m, plan.with_measurements(y))
    return d, yaml_path


def test_identify_writes_the_fitted_machine(files, capsys):
    d, yaml_path = files
    out = d / "fitted.yaml"
    code = main(["identify", "--machine", str(yaml_path), "--measurements", str(d / "data.csv"),
                 "--parameters", ACT, "--noise", "0.01", "--out", str(out), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["adequate"] is True and doc["undetermined"] == []
    records = np.loadtxt(d / "data.csv", delimiter=",", skiprows=1, ndmin=2)[:, 0]
    assert doc["schema"] == "pmstiff.identify/1" and doc["records"] == len(set(records))
    est = [p["estimate"] for p in doc["parameters"]]
    sig = [p["sigma"] for p in doc["parameters"]]
    assert np.all(np.abs(np.array(est) - TRUE) < 3 * np.array(sig))
    fitted = Mechanism.load(out)
    assert [fitted.actuator_stiffness[f"leg{i}_p"] for i in (1, 2, 3)] == est
    fig = d / "fit.png"
    code = main(["identify", "--machine", str(yaml_path), "--measurements", str(d / "data.csv"),
                 "--parameters", "actuator:leg1_p+actuator:leg2_p+actuator:leg3_p", "--figure", str(fig)])
    text = capsys.readouterr().out
    assert code == 0 and "actuator:leg1_p+actuator:leg2_p+actuator:leg3_p" in text and "residual RMS" in text
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f"wrote {fig}" in text


def test_identify_nonlinear(files, capsys, tmp_path):
    """--nonlinear fits the nonlinear model: noiseless records of it (4 records, 2 springs per member) give back
    the true values."""
    d, yaml_path = files
    m = Mechanism.load(yaml_path)
    plan = read_records(m, d / "data.csv").subset(np.arange(4))
    y = predict(with_values(m, ACT.split(","), TRUE), plan, nonlinear=True, elements=2)
    write_records(tmp_path / "nl.csv", m, plan.with_measurements(y))
    args = ["identify", "--machine", str(yaml_path), "--measurements", str(tmp_path / "nl.csv"), "--parameters", ACT]
    assert main(args + ["--nonlinear", "--elements", "2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["model"] == "nonlinear" and doc["rounds"] >= 2
    assert np.allclose([p["estimate"] for p in doc["parameters"]], TRUE, rtol=1e-4)
    assert main(args) == 0
    assert "3 parameters, linear model" in capsys.readouterr().out


@pytest.mark.parametrize("extra, message", [
    (["--parameters", "actuator:leg7_p"], "parameter 'actuator:leg7_p': 'leg7_p' is not a compliant actuator"),
    (["--parameters", ACT, "--out", "fitted.txt"], "--out"),
    (["--parameters", "actuator:leg1_p,,x"], "expected names separated by commas"),
    (["--parameters", ACT, "--figure", "fit.gif"], "--figure"),
    (["--parameters", ACT, "--elements", "2"], "--elements 2: an option of --nonlinear"),
    (["--parameters", ACT, "--nonlinear", "--elements", "x"], "--elements x: expected a whole number from 1 to 64"),
])
def test_identify_errors_are_one_line_and_write_nothing(files, capsys, extra, message, tmp_path):
    d, yaml_path = files
    args = ["identify", "--machine", str(yaml_path), "--measurements", str(d / "data.csv")] + extra
    for name in ("fitted.txt", "fit.gif"):
        if name in args:
            args[args.index(name)] = str(tmp_path / name)
    if "--out" not in extra:
        args += ["--out", str(tmp_path / "fitted.yaml")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pmstiff: error: ") and message in err
    assert list(tmp_path.iterdir()) == []


def test_plan_measurements_then_identify(files, capsys):
    """The plan's records are design_experiment's; filled in with measurements, pmstiff identify takes the file."""
    d, yaml_path = files
    rng = np.random.default_rng(2)
    poses = {"z": rng.uniform(0.6, 0.7, 10), "rx": rng.uniform(-0.1, 0.1, 10), "ry": rng.uniform(-0.1, 0.1, 10)}
    lines = "".join(f"{a:.17g},{b:.17g},{c:.17g}\n" for a, b, c in zip(*poses.values()))
    (d / "poses.csv").write_text("z,rx,ry\n" + lines)
    loads = "0,0,-30000,0,0,0;0,0,0,3000,0,0;0,0,0,0,3000,0"
    plan_csv = d / "plan.csv"
    code = main(["plan-measurements", "--machine", str(yaml_path), "--candidates", str(d / "poses.csv"),
                 "--wrenches", loads, "--parameters", ACT, "-n", "6", "--targets", "200,0,0;-100,170,0",
                 "--out", str(plan_csv)])
    cap = capsys.readouterr()
    text = cap.out
    assert code == 0 and f"wrote {plan_csv}" in text, cap.err
    m = Mechanism.load(yaml_path)
    w = np.array([[0, 0, -3e4, 0, 0, 0], [0, 0, 0, 3e3, 0, 0], [0, 0, 0, 0, 3e3, 0]], float)
    direct = design_experiment(m, poses, w, ACT.split(","), 6, targets=[[0.2, 0, 0], [-0.1, 0.17, 0]], noise=1e-5)
    table = [line.split(None, 3) for line in text.splitlines() if line.strip()[:1].isdigit() and "z = " in line]
    assert [int(r[0]) for r in table] == list(direct.index)
    for r in table:                                         # each record's pose, printed in mm and deg
        k = int(r[1])
        shown = dict(kv.split(" = ") for kv in r[3].split(", "))
        assert np.allclose([float(shown[c]) for c in ("z", "rx", "ry")],
                           [1e3 * poses["z"][k], np.degrees(poses["rx"][k]), np.degrees(poses["ry"][k])], rtol=1e-5)
    with pytest.raises(InputError, match="column dx: got ''"):
        read_records(m, plan_csv)
    rows = list(csv.reader(plan_csv.read_text().splitlines()))
    plan = records(m, task={c: [float(r[1 + k]) for r in rows[1::2]] for k, c in enumerate(("z", "rx", "ry"))},
                   wrench=[[float(v) for v in r[4:10]] for r in rows[1::2]], targets=[[0.2, 0, 0], [-0.1, 0.17, 0]])
    y = predict(with_values(m, ACT.split(","), TRUE), plan)
    for k, r in enumerate(rows[1:]):
        r[-3:] = [repr(float(v)) for v in y[k // 2, k % 2]]
    plan_csv.write_text("\n".join(",".join(r) for r in rows) + "\n")
    code = main(["identify", "--machine", str(yaml_path), "--measurements", str(plan_csv), "--parameters", ACT,
                 "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and np.allclose([p["estimate"] for p in doc["parameters"]], TRUE, rtol=1e-6)


def test_measurements_in_mm_fail_on_one_line_that_keeps_the_warning(files, capsys, tmp_path):
    """Displacements written in mm: the fit diverges (stiffnesses to 0). It said K_M was singular, and the
    reader's "in mm?" warning was dropped with the failed run; the one error line now says the fit diverged,
    the measurements against the described prediction (about 1000×), and carries the warning."""
    d, yaml_path = files
    m = Mechanism.load(yaml_path)
    rec = read_records(m, d / "data.csv")
    with pytest.warns(Warning):
        write_records(tmp_path / "mm.csv", m, rec.with_measurements(rec.displacement * 1e3))
    out = tmp_path / "fit.yaml"
    code = main(["identify", "--machine", str(yaml_path), "--measurements", str(tmp_path / "mm.csv"),
                 "--parameters", ACT, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and not out.exists()
    ratio = float(err.split("the measured displacements are ")[1].split("×")[0])
    assert 700 < ratio < 1400
    assert "the fit diverged" in err and "(after the warning: displacement:" in err and "in mm?" in err


def test_a_noise_given_in_metres_warns(files, capsys):
    """--noise 1e-5 (the data's σ in m, typed where mm are expected): 0.01 µm, finer than any deflection
    measurement; it said only "against the noise 1e-05 mm"."""
    d, yaml_path = files
    args = ["identify", "--machine", str(yaml_path), "--measurements", str(d / "data.csv"), "--parameters", ACT]
    assert main(args + ["--noise", "1e-5"]) == 0
    assert "pmstiff: warning: --noise 1e-05 mm is under 0.1 µm: --noise is in mm (a value in m?)" in capsys.readouterr().err
    assert main(args + ["--noise", "0.01"]) == 0
    assert "warning" not in capsys.readouterr().err
