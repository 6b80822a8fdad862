"""The notebooks: kept without outputs, and each runs end to end in a fresh kernel.

Every ``notebooks/*.ipynb`` is executed with nbclient in a kernel ``python3`` of the
interpreter running the tests, from a temporary working folder, with warnings turned into
errors (as ``filterwarnings = error`` does for the tests) and the inline matplotlib backend a
notebook user has. A failing cell fails the test with its number, source and traceback.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT_S = 180        # per cell; the notebooks take seconds
STARTUP_TIMEOUT_S = 120
ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")

# Run before the notebook's own cells: the kernel must be this interpreter, import this tree,
# raise on warnings (but those of the kernel machinery itself), and draw inline as in Jupyter.
SETUP = f"""\
import sys, warnings
assert sys.prefix == {sys.prefix!r}, f"kernel python3 is {{sys.executable}}, not the tests'"
sys.path.insert(0, {str(ROOT)!r})
warnings.simplefilter("error")
warnings.filterwarnings("default", module=r"(ipykernel|IPython|jupyter_client|zmq|tornado)(\\.|$)")
get_ipython().run_line_magic("matplotlib", "inline")
"""


def stored_outputs(nb) -> list[int]:
    """Indices of the code cells stored with outputs or an execution count."""
    return [i for i, c in enumerate(nb.cells) if c.cell_type == "code"
            and (c.get("outputs") or c.get("execution_count") is not None)]


def execute(nb, cwd: Path, name: str):
    """Run `nb` in place, cell by cell, in a fresh kernel working in `cwd`; a failing cell
    fails the test with its index and the error (colours stripped)."""
    client = NotebookClient(nb, timeout=CELL_TIMEOUT_S, startup_timeout=STARTUP_TIMEOUT_S,
                            kernel_name="python3", resources={"metadata": {"path": str(cwd)}})
    with client.setup_kernel():
        nb.cells.insert(0, new_code_cell(SETUP))     # nbclient stores a cell at its index
        try:
            client.execute_cell(nb.cells[0], 0, store_history=False)
        except CellExecutionError as err:
            pytest.fail(f"{name}: the test's kernel set-up failed:\n{ANSI.sub('', str(err))}",
                        pytrace=False)
        finally:
            nb.cells.pop(0)
        for i, cell in enumerate(nb.cells):
            try:
                client.execute_cell(cell, i)
            except (CellExecutionError, CellTimeoutError, DeadKernelError) as err:
                pytest.fail(f"{name}: cell {i} failed:\n{ANSI.sub('', str(err))}", pytrace=False)
    return nb


def _ids(paths):
    return [p.name for p in paths]


def test_the_notebooks_are_there():
    assert "01_flight_test_time_histories.ipynb" in _ids(NOTEBOOKS), _ids(NOTEBOOKS)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    dirty = stored_outputs(nb)
    assert not dirty, (f"{path.name}: code cells {dirty} are stored with outputs or execution "
                       f"counts; clear them (jupyter nbconvert --clear-output --inplace)")
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3", nb.metadata
    assert any(c.cell_type == "markdown" for c in nb.cells)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_runs_end_to_end(path, tmp_path):
    nb = execute(nbformat.read(path, as_version=4), tmp_path, path.name)
    errors = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"
              for o in c.outputs if o.output_type == "error"]
    assert not errors, f"{path.name}: cells {errors} produced errors"
    # every cell that draws (calls a plot_ function) shows its figure inline
    drawing = [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and "plot_" in c.source]
    shown = [i for i in drawing if any(o.output_type == "display_data"
                                       and "image/png" in o.get("data", {})
                                       for o in nb.cells[i].outputs)]
    assert shown == drawing, (f"{path.name}: cells {sorted(set(drawing) - set(shown))} drew "
                              f"no figure")


def test_the_checks_catch_outputs_failing_cells_and_warnings(tmp_path):
    """The checks above can fail: stored outputs are found, a failing cell is reported by
    its index with its error, a warning is an error, and the kernel works in the tmp folder."""
    nb = new_notebook(cells=[new_markdown_cell("# t"),
                             new_code_cell("import os\nprint(os.getcwd())"),
                             new_code_cell("1 / 0")])
    assert stored_outputs(nb) == []
    nb.cells[1].execution_count = 1
    assert stored_outputs(nb) == [1]
    nb.cells[1].execution_count = None
    with pytest.raises(pytest.fail.Exception, match=r"(?s)cell 2 failed.*ZeroDivisionError"):
        execute(nb, tmp_path, "t.ipynb")
    assert nb.cells[1].outputs[0].text.strip() == str(tmp_path)
    assert stored_outputs(nb) == [1, 2]
    nb.cells[2].source = "import warnings\nwarnings.warn('careful', UserWarning)"
    with pytest.raises(pytest.fail.Exception, match=r"(?s)cell 2 failed.*UserWarning: careful"):
        execute(nb, tmp_path, "t.ipynb")
