"""The paper machine's one FE module and its old names: the same functions, no OpenSees needed."""

from __future__ import annotations

from pmstiff import fea
from pmstiff.fea import deform as frontend
from pmstiff.fea import paper, paper_nonlinear


def test_old_names_are_the_paper_module():
    assert paper_nonlinear.deformation is paper.nonlinear_deformation
    assert paper_nonlinear.deformation_path is paper.deformation_path
    assert paper_nonlinear.load_sweep is paper.load_sweep
    assert frontend.convergence_study is paper.convergence_study is fea.convergence_study
    assert frontend.upr_pru_spec is paper.upr_pru_spec
    assert fea.deformation is frontend.deformation
