"""The notebooks under ``notebooks/`` run top to bottom on the embedded data (nbclient, the
``python3`` kernel of this environment) in name order (03 plays the skill 02 taught), draw
their figures, and are committed without outputs."""

import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
#: figures each notebook must draw (its plots, as PNG outputs)
MIN_FIGURES = {"01_learning_from_observation.ipynb": 5, "02_teach_and_refine.ipynb": 4,
               "03_autonomous_assembly.ipynb": 2}


def test_there_are_notebooks():
    assert [p.name for p in NOTEBOOKS if p.name in MIN_FIGURES] == sorted(MIN_FIGURES)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_is_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name}: strip the outputs"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs_and_draws_its_figures(path, pbd_ctrl, monkeypatch):
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's inline backend draws PNGs
    monkeypatch.setenv("PBD_CTRL", pbd_ctrl)
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    errors = [o for o in outputs if o.output_type == "error"]
    assert not errors, f"{path.name}: {errors[0].ename}: {errors[0].evalue}"
    figures = sum(1 for o in outputs if o.output_type == "display_data" and "image/png" in o.data)
    assert figures >= MIN_FIGURES.get(path.name, 1), f"{path.name}: {figures} figures"
