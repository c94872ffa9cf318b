"""The failure-mechanism notebook runs on the small map shipped in data/ (issue 4)."""

import os

import nbformat
from nbclient import NotebookClient

HERE = os.path.dirname(__file__)


def test_failure_mechanism_notebook_executes():
    path = os.path.join(HERE, "..", "notebooks", "failure_mechanism_map.ipynb")
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": os.path.join(HERE, "..", "notebooks")}}
                   ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "BTS peak" in text and "scenarios" in text
