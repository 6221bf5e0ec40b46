"""The model from measurements: fit described elastic values to measured displacements (docs/identify.md).

:func:`identify` fits, :func:`design_experiment` chooses which records to measure; the records come from
arrays (:func:`records`) or a CSV file (:func:`read_records`). Only the :class:`pmstiff.Mechanism` API and
the engine's elastic layout are used.
"""

from __future__ import annotations

from .design import ExperimentDesign, design_experiment
from .fit import Identification, identify, predict
from .parameters import Parameter, parse_parameters, with_values
from .records import Records, read_records, records, write_records

__all__ = ["identify", "Identification", "design_experiment", "ExperimentDesign", "Records", "records",
           "read_records", "write_records", "predict", "with_values", "Parameter", "parse_parameters"]
