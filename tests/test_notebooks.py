"""Every notebook runs end to end (QUICK = True) and is committed without outputs."""

from pathlib import Path

import nbformat
import pytest
from jupyter_client.manager import AsyncKernelManager
from nbclient import NotebookClient
from nbclient.util import run_sync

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


# What a notebook's Markdown outputs must show, beyond running without an error and a figure.
SHOWS = {"hri_setpoint": ["displacement / (F/K_m)", "ours"]}


@pytest.fixture(scope="module")
def kernel():
    """One kernel for the notebooks here (a new one after a notebook that killed it): a
    kernel's start and the package's imports cost ≈ 4 s of CPU, more than most quick notebooks
    themselves. Each notebook starts from an empty namespace (``%reset -f``), so a name it does
    not define itself is still an error."""
    managers = []

    def manager():
        if managers and managers[-1].has_kernel and not run_sync(managers[-1].is_alive)():
            run_sync(managers.pop().shutdown_kernel)(now=True)
        if not managers:
            managers.append(AsyncKernelManager(kernel_name="python3"))
        return managers[-1]

    yield manager
    if managers and managers[-1].has_kernel:
        run_sync(managers[-1].shutdown_kernel)(now=True)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_executes(path, kernel):
    nb = nbformat.read(path, as_version=4)
    flags = [c for c in nb.cells if c.cell_type == "code" and c.source.startswith("QUICK = ")]
    assert len(flags) == 1, "each notebook has one 'QUICK = ...' parameter cell"
    flags[0].source = "QUICK = True"
    reset = nbformat.v4.new_code_cell("%reset -f")
    nb.cells.insert(0, reset)
    client = NotebookClient(nb, km=kernel(), timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(Path.cwd())}})
    try:
        client.execute()
    finally:
        if client.kc is not None:
            client.kc.stop_channels()
    nb.cells.remove(reset)
    codes = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in codes)
    outputs = [o for c in codes for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any("image/png" in o.get("data", {}) for o in outputs)
    text = "".join(str(o.get("data", {}).get("text/markdown", "")) for o in outputs)
    assert all(s in text for s in SHOWS.get(path.stem, [])), text
