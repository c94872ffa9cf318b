"""The notebooks run on the small datasets shipped in results/: the failure-mechanism map
(issue 4), Appendix A's fracture process zone (issue 22), the scratch test's E-S diagram
(issue 21) and Chapter IV's size effect (issue 20)."""

import os

import nbformat
import pytest
from helpers import REPO
from nbclient import NotebookClient

NOTEBOOKS = os.fspath(REPO / "notebooks")


def _run(name: str) -> str:
    """Execute ``notebooks/name`` (as from its folder); refuse an error output and fewer
    than three figures shown inline (one per figure cell, not only files); return the
    printed text."""
    nb = nbformat.read(os.path.join(NOTEBOOKS, name), as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": NOTEBOOKS}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    images = [o for o in outputs if o.get("output_type") == "display_data"
              and "image/png" in o.get("data", {})]
    assert len(images) >= 3
    return "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")


@pytest.mark.parametrize("name, printed", [
    # the BTS map with its scenarios
    ("failure_mechanism_map.ipynb", ["BTS peak", "scenarios"]),
    # the notched-beam sweep's stage and FPZ tables
    ("appendix_a_fpz.ipynb", ["FPZ width at the peak (mm)", "FPZ length", "stage ", "stage ",
                              "low/intermediate/high"]),
    # the scratch sweep's table and each material's cutting point
    ("scratch_es_diagram.ipynb", ["F_h", "cutting point S*"]),
    # the table per lambda with the Bazant fit and the thesis' stated trend, the notched
    # series and the crack maps per D
    ("chapter4_size_effect.ipynb", ["lambda = 0.8 (3pb-rebar", "lambda = 1.6 (3pb-rebar",
                                    "Bazant fit", "Bazant fit", "thesis Section 4.4",
                                    "thesis Section 4.4", "mean +- std",
                                    "change of the mean from D = 25 to 100 mm", "by the peak",
                                    "micro-cracks over"]),
])
def test_notebook_executes_and_prints_its_tables(name, printed):
    text = _run(name)
    for phrase in set(printed):
        assert text.count(phrase) >= printed.count(phrase), phrase
