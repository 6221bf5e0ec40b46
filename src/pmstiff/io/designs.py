"""Design files for ``sweep --designs`` and :func:`pmstiff.explore.load_designs`.

- TOML: one ``[[design]]`` table per design, fields as in a ``--design`` file (SI units:
  m, Pa, rad; missing fields keep Table 1's value).
- CSV: a header row of field names (``l1, l2, l3, l4, l, d, E, G, nu, shear_coefficient,
  h, z_min, z_max, beta_limit, gamma_limit, name``, any subset), then one design per row
  in SI units; an empty cell keeps Table 1's value.
"""

from __future__ import annotations

import csv
import dataclasses
import sys
from dataclasses import fields
from pathlib import Path

from ..errors import DesignError, InputError
from ..machines import gallery
from ..machines.upr_pru.design import Design

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _design_from_table(table: dict, where: str):
    known = {f.name for f in fields(Design)} | {"z_min", "z_max"}
    unknown = sorted(set(table) - known)
    if unknown:
        raise DesignError(f"{where}: unknown field(s) {unknown}: expected some of {sorted(known)}")
    table = dict(table)
    if "z_min" in table or "z_max" in table:
        z0, z1 = Design().z_range
        table["z_range"] = (table.pop("z_min", z0), table.pop("z_max", z1))
    elif isinstance(table.get("z_range"), list):
        table["z_range"] = tuple(table["z_range"])
    try:
        return Design(**table)
    except DesignError as exc:
        raise DesignError(f"{where}: {exc}") from None


def _gallery_design(machine: str, table: dict, where: str):
    """A gallery machine's ``Params``, or ``{**fields, "name": label}`` when the table names the design
    (a label for the sweep's ``name`` coordinate, not a generator parameter)."""
    table = dict(table)
    label = table.pop("name", None)
    try:
        design = gallery.params(machine, **table)
    except (DesignError, InputError) as exc:
        raise DesignError(f"{where}: {exc}") from None
    return design if label is None else {**dataclasses.asdict(design), "name": str(label)}


def _labelled(designs: list) -> list:
    """Gallery designs as given, or every one with a ``name`` (empty where none) once one has it."""
    if not any(isinstance(d, dict) for d in designs):
        return designs
    return [d if isinstance(d, dict) else {**dataclasses.asdict(d), "name": ""}
            if dataclasses.is_dataclass(d) else d for d in designs]


def load_designs(path: str | Path, machine: str | None = None) -> list:
    """Designs from a TOML (``[[design]]`` tables) or CSV (one row per design) file, SI units.

    Without ``machine`` they are 2UPR–2PRU ``Design`` fields; with a gallery ``machine`` id, that
    generator's parameters (``pmstiff.machines.gallery.parameters(machine)``; missing ones keep their default).

    Raises:
        DesignError: missing or unreadable file, bad syntax, unknown or bad field.
    """
    make = _design_from_table if machine is None else (lambda table, where: _gallery_design(machine, table, where))
    path = Path(path)
    if not path.is_file():
        raise DesignError(f"designs file {str(path)!r} does not exist or is not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DesignError(f"designs file {str(path)!r} cannot be read: {exc}") from None
    suffix = path.suffix.lower()
    if suffix == ".toml":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise DesignError(f"designs file {str(path)!r} is not valid TOML: {exc}") from None
        tables = data.get("design")
        if set(data) - {"design"} or not isinstance(tables, list) or not tables \
                or not all(isinstance(t, dict) for t in tables):
            raise DesignError(f"designs file {str(path)!r}: expected one or more [[design]] tables "
                              "and nothing else")
        return _labelled([make(t, f"{path} design {i + 1}") for i, t in enumerate(tables)])
    if suffix == ".csv":
        rows = list(csv.DictReader(text.splitlines()))
        if not rows:
            raise DesignError(f"designs file {str(path)!r}: expected a header row and one row per design")
        out = []
        for i, row in enumerate(rows):
            table = {}
            for key, value in row.items():
                key = (key or "").strip()
                value = (value or "").strip()
                if value == "":
                    continue
                if key == "name":
                    table[key] = value
                    continue
                try:
                    table[key] = float(value)
                except ValueError:
                    raise DesignError(f"{path} row {i + 2}: field {key!r} = {value!r}: expected a number "
                                      "(SI units)") from None
            out.append(make(table, f"{path} row {i + 2}"))
        return _labelled(out)
    raise DesignError(f"designs file {str(path)!r}: expected a .toml or .csv file")
