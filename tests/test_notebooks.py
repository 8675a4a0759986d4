"""Every notebook runs end to end (QUICK = True) and is committed without outputs."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted(Path("notebooks").glob("*.ipynb"))
PAPER = [
    "fig3_observers.ipynb", "fig4_networks.ipynb", "fig5_model_error_figure_eight.ipynb",
    "fig6_model_error_exciting.ipynb", "fig7_virtual_fixture.ipynb",
]


def test_one_notebook_per_paper_figure():
    names = {p.name for p in NOTEBOOKS}
    assert set(PAPER) <= names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, path


# hri_setpoint.ipynb is executed (and its content checked) by tests/experiments/test_hri_setpoint.py
EXECUTED_HERE = [p for p in NOTEBOOKS if p.stem != "hri_setpoint"]


@pytest.mark.slow
@pytest.mark.parametrize("path", EXECUTED_HERE, ids=lambda p: p.stem)
def test_notebook_executes(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    flags = [c for c in nb.cells if c.cell_type == "code" and c.source.startswith("QUICK = ")]
    assert len(flags) == 1, "each notebook has one 'QUICK = ...' parameter cell"
    flags[0].source = "QUICK = True"
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(Path.cwd())}}).execute()
    codes = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in codes)
    errors = [o for c in codes for o in c.outputs if o.output_type == "error"]
    assert not errors
