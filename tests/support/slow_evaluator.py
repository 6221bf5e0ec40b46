"""A deliberately slow sweep evaluator for the Dask tests (importable by worker processes).

It computes exactly what :data:`pmstiff.explore.sweep.UPR_PRU` computes, then sleeps,
and leaves one marker file per finished task (named by the worker's pid).
"""

import os
import time
import uuid
from pathlib import Path


def slow_evaluate(marker_dir, delay, design, z, beta, gamma, wrench):
    from pmstiff.explore.sweep import UPR_PRU
    out = UPR_PRU.evaluate(design, z, beta, gamma, wrench)
    time.sleep(delay)
    Path(marker_dir, f"{os.getpid()}-{design.digest()}-{z[0]:.4f}-{uuid.uuid4().hex[:6]}").touch()
    return out
