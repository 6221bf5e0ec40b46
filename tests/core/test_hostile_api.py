"""A sweep of hostile input over the Mechanism API (issue 24, item 3) on the gallery 3-RPS, 6-UPS and Delta.

Each case either raises a :class:`pmstiff.errors.PmStiffError` subclass whose message names the bad
value (a regular expression per case), or returns what the API documents for it: finite values, NaN
rows under ``on_invalid="nan"``, or finite values with a :class:`PmStiffWarning`. Anything else —
an error from outside the family (numpy's LinAlgError, a TypeError), a silent NaN, an unexpected
warning — fails the case. Description-level cases edit the files :func:`pmstiff.gallery.write`
writes, as a user would. Each machine is built once per module.
"""

from __future__ import annotations

import dataclasses
import re
import warnings

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.errors import ConvergenceError, InputError, PmStiffError, PmStiffWarning, SingularPoseError
from tests.support.machines import rps3

MACHINES = ("3-rps", "6-ups", "delta")
W = np.array([10.0, -20.0, 300.0, 1.0, -2.0, 0.5])


# -- what a case expects ------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Raises:
    kind: type
    match: str


@dataclasses.dataclass(frozen=True)
class Finite:
    """Finite values, no warning."""


@dataclasses.dataclass(frozen=True)
class Warns:
    """Finite values and a PmStiffWarning matching ``match``."""
    match: str


@dataclasses.dataclass(frozen=True)
class NanRows:
    """An array of ``n`` rows: NaN exactly on ``rows``, finite elsewhere."""
    rows: tuple
    n: int


def _finite(value) -> bool:
    if value is None or isinstance(value, (str, bool, int)):
        return True
    if isinstance(value, float):
        return bool(np.isfinite(value))
    if isinstance(value, np.ndarray):
        return value.dtype.kind not in "fc" or bool(np.isfinite(value).all())
    if dataclasses.is_dataclass(value):
        return all(_finite(getattr(value, f.name)) for f in dataclasses.fields(value))
    if isinstance(value, dict):
        return all(_finite(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_finite(v) for v in value)
    return bool(np.isfinite(np.asarray(value, float)).all())


def check(call, expect) -> None:
    """Run ``call()`` and assert the outcome ``expect``; the assertion message says what happened."""
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        try:
            out = call()
        except PmStiffError as exc:
            assert isinstance(expect, Raises), f"raised {type(exc).__name__}: {exc}; expected {expect}"
            assert isinstance(exc, expect.kind), f"raised {type(exc).__name__}: {exc}; expected {expect}"
            assert re.search(expect.match, str(exc)), f"message {str(exc)!r} does not match {expect.match!r}"
            return
        except Exception as exc:                     # outside the family: always wrong
            raise AssertionError(f"raised {type(exc).__name__} (not a PmStiffError): {exc}") from exc
    ours = [str(w.message) for w in seen if issubclass(w.category, PmStiffWarning)]
    assert not isinstance(expect, Raises), f"returned {type(out).__name__} without raising; expected {expect}"
    if isinstance(expect, NanRows):
        a = np.asarray(out, float)
        assert a.shape[0] == expect.n, f"shape {a.shape}; expected {expect.n} rows"
        flat = a.reshape(expect.n, -1)
        nan = np.isnan(flat).all(1)
        assert nan.tolist() == [i in expect.rows for i in range(expect.n)], f"NaN rows {np.flatnonzero(nan)}"
        assert np.isfinite(flat[~nan]).all(), "a row is partly NaN"
        assert not ours, f"unexpected warning(s) {ours}"
        return
    assert _finite(out), f"returned non-finite values: {out!r}"
    if isinstance(expect, Warns):
        assert any(re.search(expect.match, t) for t in ours), f"warnings {ours} do not match {expect.match!r}"
    else:
        assert not ours, f"unexpected warning(s) {ours}"


# -- the machines ---------------------------------------------------------------------------------
class Ctx:
    """One gallery machine and the inputs the cases start from."""

    def __init__(self, name: str) -> None:
        self.name = name
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PmStiffWarning)
            self.m = m = gallery.build(name)
            self.home = m.home
            t = m.task_values(self.home)
            first = m.task_coordinates[0]
            step = 0.01 * m.length_scale if first in "xyz" else 0.02
            self.task = t
            self.Q = m.assemble(task=dict(t, **{first: t[first] + np.array([0.0, step, -step])}))
        self.nq = m.model.nq
        self.off = self.home + 0.05                      # every coordinate moved: the loops open
        Qbad = self.Q.copy()
        Qbad[1] = self.off
        self.Qbad = Qbad
        self.acts = m.actuator_values(self.home)


@pytest.fixture(scope="module")
def ctx():
    built: dict[str, Ctx] = {}

    def get(name: str) -> Ctx:
        if name not in built:
            built[name] = Ctx(name)
        return built[name]
    return get


# -- the cases: (id, call(c), expected outcome) --------------------------------------------------------
ELASTIC = {                                   # method -> call with q
    "stiffness": lambda c, q: c.m.stiffness(q),
    "compliance": lambda c, q: c.m.compliance(q),
    "deformation": lambda c, q: c.m.deformation(q, W),
    "stiffness_index": lambda c, q: c.m.stiffness_index(q, W),
    "solve": lambda c, q: c.m.solve(q, W),
    "modes": lambda c, q: c.m.modes(q, 3),
    "mass_matrix": lambda c, q: c.m.mass_matrix(q),
}
KINEMATIC = {
    "closure_residual": lambda c, q: c.m.closure_residual(q),
    "mobility": lambda c, q: c.m.mobility(q),
    "placement": lambda c, q: c.m.placement(q, c.m.platform_frame).translation,
    "task_values": lambda c, q: c.m.task_values(q),
    "actuator_values": lambda c, q: c.m.actuator_values(q),
    "closed_loop_jacobian": lambda c, q: c.m.closed_loop_jacobian(q),
    "equilibrium": lambda c, q: c.m.equilibrium(q, W),
    "tangent_stiffness": lambda c, q: c.m.tangent_stiffness(q, W),
    "limb_wrenches": lambda c, q: c.m.limb_wrenches(q),
}
BAD_Q = {                                     # kind -> (q from the context, message pattern)
    "none": (lambda c: None, r"configuration None"),
    "string": (lambda c: "home", r"configuration 'home'"),
    "strings": (lambda c: ["0.1"] * c.nq, r"configuration \['0\.1', '0\.1'"),
    "short": (lambda c: c.home[:-1], r"shape \(\d+,\).*expected \(\d+,\)"),
    "3d": (lambda c: c.home[None, None], r"shape \(1, 1, \d+\)"),
    "nan": (lambda c: np.where(np.arange(c.nq) == 1, np.nan, c.home), r"not finite \(q\[1\] = nan\)"),
    "inf": (lambda c: np.where(np.arange(c.nq) == 1, np.inf, c.home), r"not finite \(q\[1\] = inf\)"),
    "bool": (lambda c: True, r"configuration True \(booleans\)"),
    "complex": (lambda c: c.home + 1j, r"configuration \(.*\+1j.*\(complex numbers\)"),
}


def _q_cases():
    out = []
    for method, call in ELASTIC.items():
        for kind, (make, pat) in BAD_Q.items():
            out.append((f"{method}-q-{kind}", lambda c, call=call, make=make: call(c, make(c)), Raises(InputError, pat)))
        out.append((f"{method}-q-not-assembled", lambda c, call=call: call(c, c.off),
                    Raises(InputError, r"closure residual \d.*assembled")))
    for method, call in KINEMATIC.items():
        for kind in ("none", "short", "nan", "strings", "complex"):
            make, pat = BAD_Q[kind]
            expect = Finite() if (kind == "none" and method == "mobility") else Raises(InputError, pat)
            out.append((f"{method}-q-{kind}", lambda c, call=call, make=make: call(c, make(c)), expect))
    for method in ("equilibrium", "tangent_stiffness"):
        out.append((f"{method}-q-not-assembled", lambda c, call=KINEMATIC[method]: call(c, c.off),
                    Raises(InputError, r"closure residual \d.*assembled")))
    return out


def _batch_cases():
    out = []
    batched = {k: ELASTIC[k] for k in ("stiffness", "compliance", "deformation", "stiffness_index", "solve")}
    for method, call in batched.items():
        out.append((f"{method}-batch-row-not-assembled", lambda c, call=call: call(c, c.Qbad),
                    Raises(InputError, r"configuration 1 of the batch.*closure residual \d")))
    nan_calls = {
        "stiffness": lambda c, Q: c.m.stiffness(Q, on_invalid="nan"),
        "compliance": lambda c, Q: c.m.compliance(Q, on_invalid="nan"),
        "deformation": lambda c, Q: c.m.deformation(Q, W, on_invalid="nan"),
        "stiffness_index": lambda c, Q: c.m.stiffness_index(Q, W, on_invalid="nan"),
    }
    for method, call in nan_calls.items():
        out.append((f"{method}-nan-row-not-assembled", lambda c, call=call: call(c, c.Qbad), NanRows((1,), 3)))
        out.append((f"{method}-nan-row-nan", lambda c, call=call: call(c, np.where(np.arange(3)[:, None] == 2,
                                                                                   np.nan, c.Q)), NanRows((2,), 3)))
        out.append((f"{method}-nan-good", lambda c, call=call: call(c, c.Q), NanRows((), 3)))
    return out


WRENCH = {
    "none": (None, r"expected a wrench \(6,\) in N, N·m; pass zeros for none"),
    "short": (np.ones(5), r"shape \(5,\)"),
    "string": ("100", r"wrench '100'"),
    "strings": (["1"] * 6, r"wrench \['1', '1'"),
    "nan": (np.r_[np.nan, np.ones(5)], r"wrench \(nan, 1, "),
    "inf": (np.r_[np.ones(5), np.inf], r"wrench \(1, 1, 1, 1, 1, inf\)"),
    "complex": (np.ones(6) + 1j, r"complex"),
    "bools": ([True] * 6, r"wrench \(True, True"),
    "huge": (np.r_[1e200, np.zeros(5)], r"Fx = 1e\+200"),
    "ragged": ([1, 2, [3, 4], 5, 6, 7], r"wrench \[1, 2, \[3, 4\], 5"),
    "3d": (np.ones((1, 1, 6)), r"wrench of shape \(1, 1, 6\)"),
}


def _wrench_cases():
    out = []
    calls = {
        "deformation": lambda c, w: c.m.deformation(c.home, w),
        "stiffness_index": lambda c, w: c.m.stiffness_index(c.home, w),
        "solve": lambda c, w: c.m.solve(c.home, w),
        "equilibrium": lambda c, w: c.m.equilibrium(c.home, w),
        "tangent_stiffness": lambda c, w: c.m.tangent_stiffness(c.home, w),
        "deformation-gravity": lambda c, w: c.m.deformation(c.home, w, gravity=(0, 0, -9.81)),
    }
    kinds = {"deformation": list(WRENCH), "stiffness_index": ["none", "short", "nan", "strings"],
             "solve": ["none", "short", "nan", "complex"], "equilibrium": ["none", "short", "nan", "bools"],
             "tangent_stiffness": ["none", "inf"], "deformation-gravity": ["none", "nan"]}
    for method, names in kinds.items():
        for kind in names:
            w, pat = WRENCH[kind]
            out.append((f"{method}-wrench-{kind}", lambda c, call=calls[method], w=w: call(c, w), Raises(InputError, pat)))
    out.append(("stiffness_index-wrench-zero", lambda c: c.m.stiffness_index(c.home, np.zeros(6)),
                Raises(InputError, r"zero")))
    mismatch = {
        "deformation": lambda c: c.m.deformation(c.Q, np.tile(W, (2, 1))),
        "stiffness_index": lambda c: c.m.stiffness_index(c.Q, np.tile(W, (2, 1))),
        "solve": lambda c: c.m.solve(c.Q, np.tile(W, (2, 1))),
        "deformation-gravity": lambda c: c.m.deformation(c.Q, np.tile(W, (2, 1)), gravity=(0, 0, -9.81)),
        "solve-gravity": lambda c: c.m.solve(c.Q, np.tile(W, (2, 1)), gravity=(0, 0, -9.81)),
    }
    for method, call in mismatch.items():
        out.append((f"{method}-wrench-batch-mismatch", call, Raises(InputError, r"2 wrenches.*3 configurations")))
    out.append(("deformation-wrench-batch-for-one-pose", lambda c: c.m.deformation(c.home, np.tile(W, (2, 1))),
                Raises(InputError, r"2 wrenches.*1 configuration")))
    out.append(("deformation-wrench-batch-matching", lambda c: c.m.deformation(c.Q, np.tile(W, (3, 1))), Finite()))
    out.append(("deformation-wrench-zeros", lambda c: c.m.deformation(c.home, np.zeros(6)), Finite()))
    return out


def _option_cases():
    out = []
    for method, call in {
        "stiffness": lambda c, v: c.m.stiffness(c.home, on_invalid=v),
        "compliance": lambda c, v: c.m.compliance(c.home, on_invalid=v),
        "deformation": lambda c, v: c.m.deformation(c.home, W, on_invalid=v),
        "stiffness_index": lambda c, v: c.m.stiffness_index(c.home, W, on_invalid=v),
        "deformation-gravity": lambda c, v: c.m.deformation(c.home, W, on_invalid=v, gravity=(0, 0, -9.81)),
        "assemble": lambda c, v: c.m.assemble(actuators=c.acts, on_invalid=v),
        "assemble-batch": lambda c, v: c.m.assemble(actuators=[c.acts], on_invalid=v),
    }.items():
        out.append((f"{method}-on_invalid-bad", lambda c, call=call: call(c, "maybe"),
                    Raises(InputError, r"on_invalid = 'maybe'")))
    for method, call in {
        "stiffness": lambda c, v: c.m.stiffness(c.home, method=v),
        "deformation": lambda c, v: c.m.deformation(c.home, W, method=v),
        "deformation-gravity": lambda c, v: c.m.deformation(c.home, W, method=v, gravity=(0, 0, -9.81)),
    }.items():
        out.append((f"{method}-method-bad", lambda c, call=call: call(c, "fast"), Raises(InputError, r"method = 'fast'")))
    gravity = {
        "string": ("down", Raises(InputError, r"gravity = 'down'")),
        "short": ((0, -9.81), Raises(InputError, r"gravity = \(0, -9\.81\)")),
        "nan": ((0, 0, np.nan), Raises(InputError, r"gravity = \(0, 0, nan\)")),
        "mm": ((0, 0, -9810.0), Warns(r"gravity .*9810 m/s²")),
        "huge": ((0, 0, -1e9), Warns(r"gravity .*1e\+09 m/s²")),
    }
    for kind, (g, expect) in gravity.items():
        out.append((f"deformation-gravity-{kind}", lambda c, g=g: c.m.deformation(c.home, W, gravity=g), expect))
        if kind != "huge":
            out.append((f"solve-gravity-{kind}", lambda c, g=g: c.m.solve(c.home, W, gravity=g).D, expect))
    for kind, g in (("string", "down"), ("nan", (0, 0, np.nan))):
        out.append((f"equilibrium-gravity-{kind}", lambda c, g=g: c.m.equilibrium(c.home, W, gravity=g),
                    Raises(InputError, r"gravity = ")))
    for v, pat in ((0, "count = 0"), (-1, "count = -1"), (2.5, "count = 2.5"), (True, "count = True"),
                   ("6", "count = '6'")):
        out.append((f"modes-count-{v!r}", lambda c, v=v: c.m.modes(c.home, v), Raises(InputError, pat)))
    for v in (0, -1, "10", 2.5):
        out.append((f"equilibrium-steps-{v!r}", lambda c, v=v: c.m.equilibrium(c.home, W, steps=v),
                    Raises(InputError, f"steps = {re.escape(repr(v))}")))
    for v in (0, 65, True, "2"):
        out.append((f"equilibrium-elements-{v!r}", lambda c, v=v: c.m.equilibrium(c.home, W, elements=v),
                    Raises(InputError, f"elements = {re.escape(repr(v))}")))
    return out


def _assemble_cases():
    out = []
    A = lambda c, v, **kw: c.m.assemble(actuators=v, **kw)          # noqa: E731
    out += [
        ("assemble-neither", lambda c: c.m.assemble(), Raises(InputError, r"exactly one of")),
        ("assemble-both", lambda c: c.m.assemble(actuators=c.acts, task=c.task), Raises(InputError, r"exactly one of")),
        ("assemble-actuators-short", lambda c: A(c, c.acts[:-1]), Raises(InputError, r"actuators = .*expected \d")),
        ("assemble-actuators-string", lambda c: A(c, "abc"), Raises(InputError, r"actuators = 'abc'")),
        ("assemble-actuators-nan", lambda c: A(c, np.r_[np.nan, c.acts[1:]]), Raises(InputError, r"nan.*not finite")),
        ("assemble-actuators-inf", lambda c: A(c, np.r_[c.acts[:-1], np.inf]), Raises(InputError, r"inf.*not finite")),
        ("assemble-actuators-3d", lambda c: A(c, c.acts[None, None]), Raises(InputError, r"actuators")),
        ("assemble-actuators-batch-nan-raise", lambda c: A(c, np.stack([c.acts, c.acts * np.nan])),
         Raises(InputError, r"pose 1 .*not finite")),
        ("assemble-actuators-batch-nan-row", lambda c: A(c, np.stack([c.acts, c.acts * np.nan, c.acts]),
                                                          on_invalid="nan"), NanRows((1,), 3)),
        ("assemble-actuators-batch-wrong-width", lambda c: A(c, np.ones((2, len(c.acts) + 1))),
         Raises(InputError, r"shape \(2, \d\)")),
        ("assemble-q0-bad", lambda c: A(c, c.acts, q0="home"), Raises(InputError, r"configuration 'home'")),
        ("assemble-q0-short", lambda c: A(c, c.acts, q0=c.home[:2]), Raises(InputError, r"shape \(2,\)")),
        ("assemble-task-not-dict", lambda c: c.m.assemble(task=[1, 2, 3]), Raises(InputError, r"task = \[1, 2, 3\]")),
        ("assemble-task-missing", lambda c: c.m.assemble(task=dict(list(c.task.items())[1:])),
         Raises(InputError, r"no value for \['\w+'\]; expected a value for each of")),
        ("assemble-task-extra", lambda c: c.m.assemble(task=dict(c.task, w=1.0)),
         Raises(InputError, r"unknown key \['w'\]; expected a value for each of")),
        ("assemble-task-extra-batch", lambda c: c.m.assemble(task={k: [v, v] for k, v in dict(c.task, w=1.0).items()}),
         Raises(InputError, r"unknown key \['w'\]; expected a value for each of")),
        ("assemble-task-string", lambda c: c.m.assemble(task=_set(c.task, 0, "up")), Raises(InputError, r"'up'")),
        ("assemble-task-nan", lambda c: c.m.assemble(task=_set(c.task, 0, np.nan)),
         Raises(InputError, r"nan.*not finite")),
        ("assemble-task-inf", lambda c: c.m.assemble(task=_set(c.task, -1, -np.inf)),
         Raises(InputError, r"inf.*not finite")),
        ("assemble-task-none-value", lambda c: c.m.assemble(task=_set(c.task, 0, None)), Raises(InputError, r"None")),
        ("assemble-task-batch-nan-raise", lambda c: c.m.assemble(task=_set(c.task, 0, _vec(c, 0, np.nan))),
         Raises(InputError, r"task pose 1 .*not finite")),
        ("assemble-task-batch-nan-row", lambda c: c.m.assemble(task=_set(c.task, 0, _vec(c, 0, np.nan)),
                                                               on_invalid="nan"), NanRows((1,), 3)),
        ("assemble-task-batch-inf-row", lambda c: c.m.assemble(task=_set(c.task, -1, _vec(c, -1, np.inf)),
                                                               on_invalid="nan"), NanRows((1,), 3)),
        ("assemble-task-batch-ragged", lambda c: c.m.assemble(task=_set(c.task, 0, [[1.0, 2.0], [3.0]])),
         Raises(InputError, r"task.*\[\[1\.0, 2\.0\], \[3\.0\]\]")),
        ("assemble-out-of-reach", lambda c: c.m.assemble(**_unreachable(c)),
         Raises(ConvergenceError, r"did not converge.*largest (at closure \[\w+, \w+\]|in task coordinate [xyz])")),
        ("assemble-out-of-reach-batch", lambda c: c.m.assemble(**_unreachable(c, (False, True))),
         Raises(ConvergenceError, r"pose 1 of the batch")),
        ("assemble-out-of-reach-batch-nan", lambda c: c.m.assemble(**_unreachable(c, (False, True, False)),
                                                                   on_invalid="nan"), NanRows((1,), 3)),
        ("assemble-out-of-reach-nan", lambda c: c.m.assemble(**_unreachable(c), on_invalid="nan")[None],
         NanRows((0,), 1)),
    ]
    return out


def _set(task: dict, k: int, value) -> dict:
    name = list(task)[k]
    return dict(task, **{name: value})


def _vec(c, k: int, bad) -> np.ndarray:
    v = np.full(3, list(c.task.values())[k])
    v[1] = bad
    return v


def _unreachable(c, rows=None) -> dict:
    """``assemble`` keywords of a pose out of reach (``rows``: a batch, True where out of reach).

    The legs of the 3-RPS and 6-UPS extend without bound (limits are not enforced), so their
    poses out of reach are leg lengths that no platform fits: one leg 1 % of its home length,
    the others 10 times theirs. The Delta's arms do not extend: its platform 50 sizes away.
    """
    if c.name == "delta":
        far = {k: v + (50 * c.m.length_scale if k in "xyz" else 0.0) for k, v in c.task.items()}
        if rows is None:
            return {"task": far}
        return {"task": {k: np.where(rows, far[k], c.task[k]) for k in c.task}}
    far = np.r_[0.01 * c.acts[0], 10 * c.acts[1:]]
    if rows is None:
        return {"actuators": far}
    return {"actuators": np.where(np.array(rows)[:, None], far, c.acts)}


def _machine_cases():
    return _q_cases() + _batch_cases() + _wrench_cases() + _option_cases() + _assemble_cases()


MACHINE_CASES = [(name, cid, call, expect) for name in MACHINES for cid, call, expect in _machine_cases()]


@pytest.mark.parametrize("name, cid, call, expect", MACHINE_CASES, ids=[f"{n}-{c}" for n, c, _, _ in MACHINE_CASES])
def test_hostile_call(ctx, name, cid, call, expect):
    check(lambda: call(ctx(name)), expect)


# -- machine-specific poses ------------------------------------------------------------------------------
def _ups_rz90(c):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmStiffWarning)
        return c.m.assemble(task=dict(c.task, rz=np.pi / 2))


SPECIFIC = [
    ("6-ups", "stiffness-singular", lambda c: c.m.stiffness(_ups_rz90(c)),
     Raises(SingularPoseError, r"keeps a mobility|balanced condition number")),
    ("6-ups", "deformation-singular", lambda c: c.m.deformation(_ups_rz90(c), W),
     Raises(SingularPoseError, r"keeps a mobility|singular")),
    ("6-ups", "modes-singular", lambda c: c.m.modes(_ups_rz90(c), 3), Raises(SingularPoseError, r"stiffness|singular")),
    ("6-ups", "stiffness-singular-nan", lambda c: c.m.stiffness(np.stack([c.home, _ups_rz90(c)]), on_invalid="nan"),
     NanRows((1,), 2)),
    ("3-rps", "assemble-far-reachable", lambda c: _far_reach(c), Finite()),
    ("3-rps", "assemble-far-reachable-actuators", lambda c: _far_reach(c, actuators=True), Finite()),
]


def _far_reach(c, actuators: bool = False):
    """3-RPS at z = 100.65 m: reachable (legs 100 m long), by continuation from home."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmStiffWarning)       # legs past their stroke
        if actuators:
            q = c.m.assemble(actuators=c.acts + 100.0)
        else:
            q = c.m.assemble(task=dict(c.task, z=100.65))
    assert c.m.closure_residual(q) < 1e-9
    return q


@pytest.mark.parametrize("name, cid, call, expect", SPECIFIC, ids=[f"{n}-{c}" for n, c, _, _ in SPECIFIC])
def test_hostile_pose(ctx, name, cid, call, expect):
    check(lambda: call(ctx(name)), expect)


# -- a spherical joint: quaternions in q ------------------------------------------------------------------
@pytest.fixture(scope="module")
def spherical():
    u, y, _ = rps3()
    y += "payload: {mass: 10.0, inertia: [0.1, 0.1, 0.1, 0, 0, 0]}\n"          # modes need a mass
    m = Mechanism.from_texts(u, y, source="rps3.yaml")
    jm = m.model.joints[m.model.getJointId("leg0_s")]
    return m, jm.idx_q


def _quat(m, i, scale, batch=False):
    q = m.home.copy()
    q[i:i + 4] *= scale
    return np.stack([m.home, q]) if batch else q


QUAT = [
    ("stiffness-zero", lambda m, i: m.stiffness(_quat(m, i, 0.0)), Raises(InputError, r"leg0_s.*norm 0\b")),
    ("stiffness-half", lambda m, i: m.stiffness(_quat(m, i, 0.5)), Raises(InputError, r"leg0_s.*norm 0\.5")),
    ("deformation-double", lambda m, i: m.deformation(_quat(m, i, 2.0), W), Raises(InputError, r"leg0_s.*norm 2")),
    ("solve-half", lambda m, i: m.solve(_quat(m, i, 0.5), W), Raises(InputError, r"leg0_s.*norm 0\.5")),
    ("modes-half", lambda m, i: m.modes(_quat(m, i, 0.5), 2), Raises(InputError, r"leg0_s.*norm 0\.5")),
    ("mass_matrix-zero", lambda m, i: m.mass_matrix(_quat(m, i, 0.0)), Raises(InputError, r"leg0_s.*norm 0\b")),
    ("equilibrium-half", lambda m, i: m.equilibrium(_quat(m, i, 0.5), W), Raises(InputError, r"leg0_s.*norm 0\.5")),
    ("stiffness-batch-half", lambda m, i: m.stiffness(_quat(m, i, 0.5, True)),
     Raises(InputError, r"configuration 1 of the batch.*leg0_s.*norm 0\.5")),
    ("stiffness-batch-nan", lambda m, i: m.stiffness(_quat(m, i, 0.5, True), on_invalid="nan"), NanRows((1,), 2)),
    ("closure_residual-half", lambda m, i: m.closure_residual(_quat(m, i, 0.5)), Raises(InputError, r"leg0_s.*norm")),
    ("stiffness-unit-within-rounding", lambda m, i: m.stiffness(_quat(m, i, 1 + 1e-13)), Finite()),
]


@pytest.mark.parametrize("cid, call, expect", QUAT, ids=[c for c, _, _ in QUAT])
def test_hostile_quaternion(spherical, cid, call, expect):
    m, i = spherical
    check(lambda: call(m, i), expect)


# -- descriptions edited as users do ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = {}
    for name in MACHINES:
        d = tmp_path_factory.mktemp(name.replace("-", ""))
        urdf, yaml_path = gallery.write(name, d)
        out[name] = (urdf.name, urdf.read_text(), yaml_path.name, yaml_path.read_text())
    return out


def _sub(pattern: str, new: str, count: int = 1):
    def edit(u, y):
        u2 = re.sub(pattern, new, u, count=count)
        assert u2 != u, pattern
        return u2, y
    return edit


def _yaml(old: str, new: str):
    def edit(u, y):
        y2 = re.sub(old, new, y, count=1)
        assert y2 != y, old
        return u, y2
    return edit


def _axis(kind: str):
    """Set the axis of the first joint of ``kind`` to 0 0 0; the joint's name goes in the pattern."""
    def edit(u, y):
        m = re.search(rf'<joint name="(\w+)" type="{kind}">(.*?)</joint>', u, re.S)
        body = re.sub(r'<axis xyz="[^"]*"/>', '<axis xyz="0 0 0"/>', m.group(2))
        return u[:m.start(2)] + body + u[m.end(2):], y
    return edit


def _first_joint(u: str, kind: str) -> str:
    return re.search(rf'<joint name="(\w+)" type="{kind}">', u).group(1)


MASS = r'<mass value="[^"]*"/>'
IXX = r'ixx="[^"]*"'
IZZ = r'izz="[^"]*"'
LINK = r"link '\w+'"
DESCRIPTIONS = [
    ("mass-negative", _sub(MASS, '<mass value="-40"/>'), rf"{LINK}.*mass.*-40"),
    ("mass-zero", _sub(MASS, '<mass value="0"/>'), rf"{LINK}.*mass.*got 0"),
    ("mass-nan", _sub(MASS, '<mass value="nan"/>'), rf"{LINK}.*mass.*nan"),
    ("mass-inf", _sub(MASS, '<mass value="1e400"/>'), rf"{LINK}.*mass.*inf"),
    ("mass-text", _sub(MASS, '<mass value="heavy"/>'), rf"{LINK}.*mass.*'heavy'"),
    ("mass-missing-value", _sub(MASS, '<mass/>'), rf"{LINK}.*mass"),
    ("mass-missing", _sub(MASS, ''), rf"{LINK}.*mass"),
    ("ixx-negative", _sub(IXX, 'ixx="-0.8"'), rf"{LINK}.*inertia.*-0\.8"),
    ("ixx-text", _sub(IXX, 'ixx="big"'), rf"{LINK}.*ixx.*'big'"),
    ("ixx-nan", _sub(IXX, 'ixx="nan"'), rf"{LINK}.*ixx.*nan"),
    ("izz-too-big", _sub(IZZ, 'izz="1000"'), rf"{LINK}.*inertia.*1000"),
    ("inertia-missing", _sub(r"<inertia [^>]*/>", ""), rf"{LINK}.*inertia"),
    ("revolute-axis-zero", _axis("revolute"), r"joint '\w+'.*axis.*0 0 0"),
    ("revolute-axis-text", _sub(r'<axis xyz="[^"]*"/>', '<axis xyz="1 zero 0"/>'), r"joint '\w+'.*axis.*1 zero 0"),
    ("yaml-list", lambda u, y: (u, "[1, 2, 3]\n"), r"expected a YAML mapping"),
    ("yaml-unknown-key", lambda u, y: (u, y + "stiffnes: 1\n"), r"unknown key.*stiffnes"),
    ("yaml-name_mot-missing-joint", _yaml(r"name_mot: \[(\w+)", r"name_mot: [nojoint"), r"'nojoint'"),
    ("yaml-closure-missing-frame", _yaml(r"closed_loop:\n- \[(\w+)", "closed_loop:\n- [noframe"), r"'noframe'"),
    ("yaml-platform-missing", _yaml(r"platform: \w+", "platform: nowhere"), r"'nowhere'"),
    ("yaml-binary", None, r"not UTF-8|UTF-8"),
    ("yaml-bad-syntax", lambda u, y: (u, y + "home: {a: [\n"), r"not valid YAML"),
    ("urdf-missing", lambda u, y: (None, y), r"cannot read"),
    ("urdf-not-xml", lambda u, y: ("<robot", y), r"not a valid URDF"),
]
PRISMATIC = [("prismatic-axis-zero", _axis("prismatic"), r"joint '\w+'.*axis.*0 0 0")]


def _description_cases():
    out = []
    for name in MACHINES:
        for cid, edit, pat in DESCRIPTIONS + (PRISMATIC if name != "delta" else []):
            out.append((name, cid, edit, pat))
    return out


DESC_CASES = _description_cases()


@pytest.mark.parametrize("name, cid, edit, pat", DESC_CASES, ids=[f"{n}-{c}" for n, c, _, _ in DESC_CASES])
def test_hostile_description(written, tmp_path, name, cid, edit, pat):
    urdf_name, u, yaml_name, y = written[name]
    yaml_path = tmp_path / yaml_name
    if edit is None:                                   # a binary file where the YAML should be
        yaml_path.write_bytes(bytes(range(256)))
        (tmp_path / urdf_name).write_text(u)
    else:
        u2, y2 = edit(u, y)
        if u2 is not None:
            (tmp_path / urdf_name).write_text(u2)
        yaml_path.write_text(y2)
    if "axis" in cid:
        kind = "prismatic" if cid.startswith("prismatic") else "revolute"
        pat = pat.replace(r"joint '\w+'", f"joint '{_first_joint(u, kind)}'")
    if "mass" in cid or "inertia" in cid or "ixx" in cid or "izz" in cid:
        pat = f"{re.escape(urdf_name)}.*" + pat
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmStiffWarning)
        check(lambda: Mechanism.load(yaml_path), Raises(InputError, pat))


LOAD = [
    ("none", lambda d: Mechanism.load(None), r"None"),
    ("int", lambda d: Mechanism.load(3), r"\b3\b"),
    ("bytes-path", lambda d: Mechanism.load(b"robot.yaml"), r"b'robot.yaml'"),
    ("directory", lambda d: Mechanism.load(d), r"cannot read"),
    ("missing", lambda d: Mechanism.load(d / "nothing.yaml"), r"nothing\.yaml"),
    ("urdf-alone", lambda d: Mechanism.load(d / "3-rps.urdf"), r"is a URDF"),
    ("second-none-type", lambda d: Mechanism.load(d / "3-rps.yaml", 5), r"\b5\b"),
    ("from_texts-none", lambda d: Mechanism.from_texts(None, None), r"None"),
    ("from_texts-bytes", lambda d: Mechanism.from_texts(None, b"name: x"), r"bytes|b'name: x'"),
    ("constructor-path", lambda d: Mechanism(str(d / "3-rps.yaml")), r"expected a Description.*Mechanism\.load\("),
    ("constructor-pathlib", lambda d: Mechanism(d / "3-rps.yaml"), r"expected a Description.*Mechanism\.load\("),
    ("constructor-none", lambda d: Mechanism(None), r"Mechanism\(None\): expected a Description"),
]


@pytest.mark.parametrize("cid, call, pat", LOAD, ids=[c for c, _, _ in LOAD])
def test_hostile_load(written, tmp_path, cid, call, pat):
    urdf_name, u, yaml_name, y = written["3-rps"]
    (tmp_path / urdf_name).write_text(u)
    (tmp_path / yaml_name).write_text(y)
    check(lambda: call(tmp_path), Raises(InputError, pat))


def test_sweep_size():
    """The sweep the issue asks for: at least 200 cases over the three machines."""
    n = len(MACHINE_CASES) + len(SPECIFIC) + len(QUAT) + len(DESC_CASES) + len(LOAD)
    assert n >= 200, n
    assert {n for n, *_ in MACHINE_CASES} == set(MACHINES)
