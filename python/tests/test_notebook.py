"""The example notebook (examples/python/grinding_curve.ipynb) runs end to end.

Needs the package's "notebook" extras (nbclient, ipykernel, matplotlib); scripts/test-python.sh
installs them and sets COMMINUTE_REQUIRE_NOTEBOOK=1, so there a missing one fails the test
instead of skipping it.
"""

import os
import time
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "python" / "grinding_curve.ipynb"


def test_grinding_curve_notebook_runs():
    required = os.environ.get("COMMINUTE_REQUIRE_NOTEBOOK") == "1"
    try:
        import nbclient
        import nbformat
    except ImportError:
        if required:
            raise
        pytest.skip("nbclient/nbformat not installed (pip install '.[notebook]')")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    t0 = time.time()
    nbclient.NotebookClient(nb, timeout=900, kernel_name="python3").execute()
    out = "".join(
        o.get("text", "")
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.get("name") == "stdout"
    )
    # The notebook's own check: the slower stirrer ends coarser (an assert in its last cell,
    # which would have raised above); and it reached its end.
    assert "notebook:" in out, out
    print(f"notebook ran in {time.time() - t0:.1f} s")
