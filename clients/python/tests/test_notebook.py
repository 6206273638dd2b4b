"""The lab notebook (examples/lab_notebook.ipynb) runs top to bottom against the live service,
in a real Jupyter kernel (nbclient), and draws its figures: what a new user opens first."""

from __future__ import annotations

import base64
from pathlib import Path

import nbformat
from nbclient import NotebookClient

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_lab_notebook_runs_and_draws_the_figures(server, monkeypatch):
    monkeypatch.setenv("REDRES_URL", server["url"])
    monkeypatch.setenv("REDRES_TOKEN", server["tokens"]["planner"])
    monkeypatch.setenv("REDRES_NOTEBOOK_FAST", "1")
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(EXAMPLES / "lab_notebook.ipynb", as_version=4)
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}}).execute()
    pngs = [
        base64.b64decode(o["data"]["image/png"])
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if "image/png" in o.get("data", {})
    ]
    # joints, carriages, metrics, det A ×2, torques/currents, snapshots, comparison, and the
    # calibration's current overlay
    assert len(pngs) == 9, len(pngs)
    assert all(p[:8] == b"\x89PNG\r\n\x1a\n" and len(p) > 10_000 for p in pngs)
    html = [o["data"]["text/html"] for c in nb.cells for o in c.get("outputs", []) if "text/html" in o.get("data", {})]
    assert any("redres-plan" in h for h in html), "the plan's card"
    assert any("peak |i| zeta1 [A]" in h for h in html), "the comparison table"
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
