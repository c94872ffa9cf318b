"""The notebooks run on the small datasets shipped in results/: the failure-mechanism map
(issue 4), the scratch test's E-S diagram (issue 21) and Chapter IV's size effect (issue
20)."""

import os

import nbformat
from helpers import REPO
from nbclient import NotebookClient

NOTEBOOKS = os.fspath(REPO / "notebooks")


def test_failure_mechanism_notebook_executes():
    path = os.path.join(NOTEBOOKS, "failure_mechanism_map.ipynb")
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": NOTEBOOKS}}
                   ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "BTS peak" in text and "scenarios" in text
    # the figures show in the notebook (inline), not only in files: one per figure cell
    images = [o for o in outputs if o.get("output_type") == "display_data"
              and "image/png" in o.get("data", {})]
    assert len(images) >= 3


def test_appendix_a_fpz_notebook_executes():
    """The Appendix A notebook (issue 22) on the small notched-beam sweep in results/: its
    stage and FPZ tables printed, its three figures drawn."""
    path = os.path.join(NOTEBOOKS, "appendix_a_fpz.ipynb")
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": NOTEBOOKS}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "FPZ width at the peak (mm)" in text and "FPZ length" in text
    assert text.count("stage ") >= 2 and "low/intermediate/high" in text
    images = [o for o in outputs if o.get("output_type") == "display_data"
              and "image/png" in o.get("data", {})]
    assert len(images) >= 3


def test_scratch_es_diagram_notebook_executes():
    """The E-S notebook (issue 21) runs on the small scratch sweep shipped in results/: its
    table, the E-S diagram with each material's cutting point, the forces against depth."""
    path = os.path.join(NOTEBOOKS, "scratch_es_diagram.ipynb")
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": NOTEBOOKS}}
                   ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "F_h" in text and "cutting point S*" in text
    images = [o for o in outputs if o.get("output_type") == "display_data"
              and "image/png" in o.get("data", {})]
    assert len(images) >= 3


def test_chapter4_size_effect_notebook_executes():
    """The Chapter IV notebook (issue 20) on the two bending sweeps shipped in results/: its
    table per lambda with the Bazant fit and the thesis' stated trend, sigma_n against D, the
    crack maps and the orientation histograms per D."""
    path = os.path.join(NOTEBOOKS, "chapter4_size_effect.ipynb")
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": NOTEBOOKS}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "lambda = 0.8 (3pb-rebar" in text and "lambda = 1.6 (3pb-rebar" in text
    assert text.count("Bazant fit") == 2 and text.count("thesis Section 4.4") == 2
    assert "mean +- std" in text and "change of the mean from D = 25 to 100 mm" in text
    assert "by the peak" in text and "micro-cracks over" in text
    images = [o for o in outputs if o.get("output_type") == "display_data"
              and "image/png" in o.get("data", {})]
    assert len(images) >= 3
