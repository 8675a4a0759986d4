"""The framework on an identified model vs the paper's 10 % scaled model (issue 7)."""

import numpy as np
import pytest

from identification.compare import compare_framework, format_comparison, main
from identification.config import load_identification_config
from identification.pipeline import run_identification, write_result

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    """The shipped identification with the best of its random excitations, not refined: the
    comparison is under test here (the refinement costs 7 of its 8 s, and changes the
    NRMSE below in the fourth digit); test_consistent checks the shipped run itself."""
    cfg = load_identification_config("configs/identification_phantom.yaml")
    cfg = cfg.model_copy(update={"excitation": cfg.excitation.model_copy(
        update={"n_restarts": 0})})
    return write_result(run_identification(cfg), tmp_path_factory.mktemp("id"), cfg.output)


def test_identified_model_feeds_the_framework(identified):
    c = compare_framework(identified, quick=True)
    print("\n" + format_comparison(c))
    for name in ("scaled", "identified"):
        for ts, nrmse in c.nrmse[name].items():
            assert np.all(nrmse <= 0.10), (name, ts)
    # the identified model has (almost) no Ŝ/ĝ error left: the network's target shrinks
    assert np.all(c.train_residual_Nm["identified"] <= c.train_residual_Nm["scaled"] * 1.05)


def test_missing_file_is_a_clean_error(capsys, tmp_path):
    assert main(["--identified", str(tmp_path / "none.yaml"), "--quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not found" in err[0]
