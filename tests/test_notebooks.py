"""Every notebook under notebooks/ executes headless (shortened runs: DRAKE_HRI_FAST=1); every one that starts a
Meshcat shows it inline (an IFrame of its URL and the line on opening it from another machine); the chapter-3
and chapter-6 notebooks run the live ``interact`` loop for a set time."""

import pathlib
import re

import nbclient
import nbformat
import pytest

#: The notebooks with a live cell: the simulated time their ``run`` reaches under DRAKE_HRI_FAST [s].
LIVE = {"03_sensor_ring_hri": 1.0, "06_fully_actuated_hri": 1.0}
NOTEBOOKS = sorted((pathlib.Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebooks found"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, monkeypatch):
    nb = nbformat.read(path, as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        f"{path.name} is committed with outputs; strip them"
    monkeypatch.setenv("DRAKE_HRI_FAST", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    html = [o["data"]["text/html"] for c in nb.cells for o in c.get("outputs", [])
            if "text/html" in o.get("data", {})]
    if "StartMeshcat(" in code:
        assert any(re.search(r'<iframe src="http://localhost:(\d+)".*ssh -L \1:localhost:\1 ', h, re.S)
                   for h in html), f"{path.name} does not show its Meshcat view inline"
    if path.stem in LIVE:
        printed = "".join(o.get("text", "") for c in nb.cells for o in c.get("outputs", []))
        match = re.search(r"t = (\d+\.\d) s simulated, (\d+\.\d+)x real time", printed)
        assert match and float(match.group(1)) == pytest.approx(LIVE[path.stem]), printed
        moved = re.search(r"held 0.5 s, moved \[m\]: \[\s*(-?\d+\.\d+)", printed)
        assert moved and float(moved.group(1)) < 0, "the 5 N push at the ring's +x point moves it along -x"


def test_notebook_view_is_an_iframe_of_the_server_with_the_tunnel_line():
    from urllib.parse import urlsplit
    from drake_hri.interact import notebook_view
    from drake_hri.viz import StartMeshcat
    meshcat = StartMeshcat()
    page = notebook_view(meshcat, height_px=300).data
    port = urlsplit(meshcat.web_url()).port
    assert f'<iframe src="{meshcat.web_url()}" width="100%" height="300"' in page
    assert f"ssh -L {port}:localhost:{port} " in page
    with pytest.raises(ValueError, match="height_px = 0"):
        notebook_view(meshcat, height_px=0)
