"""``python -m phantom_ctrl.reproduce --quick``: every figure and every table in REPORT.md."""

import pytest

from phantom_ctrl.reproduce import main

pytestmark = pytest.mark.slow


def test_quick_reproduction_writes_every_figure_and_table(tmp_path):
    out = tmp_path / "rep"
    assert main(["--quick", "--quiet", "--out", str(out)]) == 0
    report = (out / "REPORT.md").read_text()
    for heading in ("Fig. 3", "Framework", "Fig. 4", "Learning curve", "Figs. 5 and 6",
                    "Fig. 7", "set-point", "Realistic sensing", "Generalisation",
                    "Collision detection"):
        assert heading in report, heading
    for header in ("rise time 10–90 % [ms]", "NRMSE NN [%]", "NRMSE j1 [%]",
                   "mean NRMSE", "model error", "peak contact force [N]",
                   "displacement / (F/K_m) [%]", "within ±2σ [%]", "trained at",
                   "out of domain [% of samples]"):
        assert header in report, header
    assert report.count("**Paper:**") >= 6
    for fig in ("Fig. 3", "Fig. 4", "Figs. 5", "Fig. 7"):  # beside each figure: which one
        assert f"**Figure:** the paper's {fig}" in report, fig
    assert "![hri_setpoint/hri_setpoint.png]" in report
    for png in ("fig3/fig3_observers.png", "fig4/fig4_networks.png",
                "fig5_fig6/fig5_model_error_figure_eight.png",
                "fig5_fig6/fig6_model_error_exciting.png", "fig7/fig7_virtual_fixture.png",
                "learning_curve/learning_curve.png", "framework/separation.png",
                "sensing/sensing.png"):
        assert (out / png).stat().st_size > 10_000, png
    from PIL import Image

    from phantom_ctrl.reproduce import QUICK_NOTE

    for png in out.rglob("*.png"):  # every quick figure says it is quick, under it
        assert Image.open(png).text.get("Comment") == QUICK_NOTE, png
    from phantom_ctrl.docs_images import REPRODUCED

    for src in REPRODUCED.values():  # what --docs-images copies from this output
        assert (out / src).is_file(), src
