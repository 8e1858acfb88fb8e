"""The example notebook runs from top to bottom (nbclient, with a kernel of this very interpreter, the
virtual environment the wheel is installed in) and draws its figures: Fig. 2 and the Monte Carlo."""

import json
import os
import sys
from pathlib import Path

import pytest

from conftest import REPO

NOTEBOOK = REPO / "examples" / "python" / "fig2_and_monte_carlo.ipynb"


def test_example_notebook_executes(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    # a kernel spec of this interpreter, so that no other Python's "python3" kernel is picked up
    spec = tmp_path / "jupyter" / "kernels" / "tether-deploy-test"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "tether-deploy test", "language": "python",
    }))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        timeout=600,
        kernel_name="tether-deploy-test",
        resources={"metadata": {"path": str(NOTEBOOK.parent)}},
    )
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 3, "Fig. 2, the Monte Carlo histograms and the scatter plot"
    text = "".join(o.get("text", "") for o in outputs)
    assert 'MonteCarloResult("chain_law24_fig5a": 20 runs, seed 20261214, 0 failed)' in text
    # the executed notebook, for a reader (python/ci.sh keeps it)
    out = os.environ.get("TETHER_NOTEBOOK_OUT")
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, out)
