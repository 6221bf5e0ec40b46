"""Command-line arguments: parsing, checking and the CLI's units (mm, deg, N, N·m).

Shared by :mod:`pmstiff.cli` and the sub-commands registered elsewhere
(:mod:`pmstiff.view.paper`, :mod:`pmstiff.report.checks`), so none of them imports the CLI.
Argument types raise ``argparse.ArgumentTypeError``, which argparse turns into one
``pmstiff: error: argument --x: ...`` line and exit status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
import warnings

import numpy as np

from ..core.description.sidecar import Tool
from ..core.spatial.screws import check_wrench
from ..errors import InputError, PmStiffWarning

WRENCH_HELP = "Fx,Fy,Fz,Mx,My,Mz at o, base axes (N and N·m)"
WRENCH_NAMES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
MM = 1e-3                     # m per mm
DEG = math.pi / 180           # rad per deg


def mm_to_m(value_mm: float) -> float:
    """A CLI length (mm) in SI (m)."""
    return float(value_mm) * MM


def deg_to_rad(value_deg: float) -> float:
    """A CLI angle (deg) in SI (rad)."""
    return float(value_deg) * DEG


def _number(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None


def finite_float(text: str) -> float:
    """argparse type: a finite number."""
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number > 0")
    return value


def int_in(low: int, high: int):
    """argparse type: an integer in [low, high]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value}: expected a whole number from {low} to {high}")
        return value
    parse.__name__ = f"int in [{low}, {high}]"
    return parse


def parse_wrench(text: str) -> np.ndarray:
    """``"Fx,Fy,Fz,Mx,My,Mz"`` (N, N·m) → array of 6 floats.

    Raises:
        InputError: not six comma-separated numbers, a component not finite (named), or one the library
            refuses (:func:`pmstiff.core.spatial.screws.check_wrench`).
    """
    parts = [p for p in str(text).replace(" ", "").split(",")]
    values = None
    if len(parts) == 6:
        try:
            values = np.array([float(p) for p in parts])
        except ValueError:
            values = None
    if values is None:
        raise InputError(f"wrench {text!r}: expected six comma-separated numbers {WRENCH_HELP}")
    bad = [f"{name} = {v:g}" for name, v in zip(WRENCH_NAMES, values) if not np.isfinite(v)]
    if bad:
        raise InputError(f"wrench {text!r}: {', '.join(bad)} not finite; expected six comma-separated "
                         f"finite numbers {WRENCH_HELP}")
    return check_wrench(values)


#: The Python API's words in messages and the command line's for them (a message is written once, in the
#: library; the command line says its own flags).
CLI_WORDS = ((re.compile(r"\(or None: chosen"), "(or no --elements: chosen"),
             (re.compile(r"\belements=None\b"), "no --elements"),
             (re.compile(r"\ban explicit elements=(?![\w])"), "an explicit --elements N"),
             (re.compile(r"\belements=(\d+|n)\b"), r"--elements \1"),
             (re.compile(r"fewer modes \(count\)"), "fewer modes (--count)"),
             (re.compile(r" or Mechanism\.load\(yaml, urdf=\.\.\.\)"), ""))


def cli_words(text: str) -> str:
    """``text`` (a library message, one line) in the command line's words: ``--elements`` for ``elements=``."""
    for pattern, words in CLI_WORDS:
        text = pattern.sub(words, text)
    return text


class WarningLines:
    """The library's warnings of one command (recorded by :func:`pmstiff.cli.entry.main`), printed as one
    ``pmstiff: warning: ...`` line each (a text once): at the command's end, or earlier through
    :func:`print_warnings` (``view`` before it serves until Ctrl-C)."""

    def __init__(self, caught: list) -> None:
        self.caught, self.seen = caught, set()

    def flush(self) -> None:
        for w in self.caught:
            text = cli_words(" ".join(str(w.message).split()))
            if issubclass(w.category, PmStiffWarning) and text not in self.seen:
                self.seen.add(text)
                print(f"pmstiff: warning: {text}", file=sys.stderr, flush=True)
        del self.caught[:]


class DeprecatedFlag(argparse.Action):
    """A flag under its 0.3 name (``new``: the 0.4 one, whose ``dest`` it sets): works until 0.5, and says so
    in one ``pmstiff: warning:`` line."""

    def __init__(self, option_strings, dest, new: str, **kwargs) -> None:
        super().__init__(option_strings, dest, nargs=0, default=False, **kwargs)
        self.new = new

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(f"pmstiff: warning: {option_string} is deprecated since pmstiff 0.4 and goes in 0.5: use {self.new}",
              file=sys.stderr, flush=True)
        setattr(namespace, self.dest, True)


#: The running command's warnings, set by :func:`pmstiff.cli.entry.main` (None outside it).
RUNNING: WarningLines | None = None


def print_warnings() -> None:
    """Print the running command's warnings so far (nothing outside :func:`pmstiff.cli.entry.main`)."""
    if RUNNING is not None:
        RUNNING.flush()


def add_progress(p) -> None:
    """``--quiet`` and ``--progress``: a progress bar on a terminal only, unless asked for."""
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--progress", action="store_true",
                   help="a progress bar even when stderr is not a terminal (default: on a terminal only)")


def show_progress(args) -> bool:
    """Whether to draw a progress bar: ``--progress``, or stderr is a terminal and no ``--quiet``.
    A log file or a pipe would otherwise fill with carriage-return updates."""
    if getattr(args, "progress", False):
        return True
    return not getattr(args, "quiet", False) and sys.stderr.isatty()


def add_design(p) -> None:
    """``--design FILE.toml``."""
    p.add_argument("--design", metavar="FILE.toml", help="design file (SI units); default: paper Table 1")


def add_pose(p, required: bool = True) -> None:
    """``--z`` (mm), ``--beta``, ``--gamma`` (deg), finite numbers (required unless ``required`` is
    False, where the command checks them itself: another machine takes ``--task`` instead)."""
    p.add_argument("--z", type=finite_float, required=required, help="height of o (mm)")
    p.add_argument("--beta", type=finite_float, required=required, help="rotation β about y (deg)")
    p.add_argument("--gamma", type=finite_float, required=required, help="rotation γ about u (deg)")


def with_tool(mech, text: str | None):
    """``mech`` with its tool at ``--tool X,Y,Z`` (mm, platform frame), or as it is for None.

    Raises:
        InputError: not three finite numbers; a machine without a platform frame.
    """
    if text is None:
        return mech
    try:
        xyz = [float(v) * 1e-3 for v in text.replace(" ", "").split(",")]
    except ValueError:
        xyz = []
    if len(xyz) != 3 or not np.isfinite(xyz).all():
        raise InputError(f"--tool {text!r}: expected three comma-separated numbers x,y,z (mm, platform frame)")
    if mech.platform_frame is None:
        raise InputError(f"--tool: {mech.name} has no platform frame to carry a tool")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        out = type(mech)(dataclasses.replace(mech.description, tool=Tool(offset=tuple(xyz))))
    for w in seen:                                   # the description's words for its tool key: said below
        if "key tool.offset" not in str(w.message):
            warnings.warn(w.message, w.category, stacklevel=2)
    far = float(np.linalg.norm(xyz))
    if far > 100.0 * mech.length_scale:
        warnings.warn(f"--tool {text}: the tool is {far * 1e3:g} mm from the platform frame's origin, over 100 "
                      f"times the machine's size ({mech.length_scale * 1e3:.4g} mm); --tool is in mm", PmStiffWarning,
                      stacklevel=2)
    elif 0 < far < 1e-3:
        warnings.warn(f"--tool {text}: the tool is {far * 1e3:g} mm from the platform frame's origin; --tool is "
                      "in mm (a point in m?)", PmStiffWarning, stacklevel=2)
    return out
