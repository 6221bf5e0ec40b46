"""The paper's tables, shipped as package data (paper units: mm, N, N·m, rad, J⁻¹)."""

from __future__ import annotations

import copy
import functools
import json
from importlib import resources


@functools.lru_cache(maxsize=1)
def _load() -> dict:
    text = resources.files("pmstiff").joinpath("data/paper_tables.json").read_text("utf-8")
    return json.loads(text)


def paper_tables() -> dict:
    """A fresh copy of ``paper_tables.json`` (paper units, as printed in the paper)."""
    return copy.deepcopy(_load())


#: Printed values the linear model shows to carry a wrong exponent, with the factor
#: that corrects them: (table, case, column) → factor. Table 3 case 4 δφ is printed
#: as 4.17e-1 in both columns; case 3 scaled by the loads gives about 4.1e-2.
MISPRINTS = {("table3", 4, "dphi_rad"): 0.1}


def table3(column: str) -> dict[int, list[float]]:
    """Table 3 deformations of one column ("theory" or "fea_ansys_beam188"), as printed.

    Values in mm (δx, δy, δz) and rad (δθ, δφ, δψ), keyed by case number.
    """
    t = _load()["table3_deformation"]
    return {int(k): list(v) for k, v in t[column].items()}
