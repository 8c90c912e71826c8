"""The documentation site builds with every reference resolved (the gallery's scripts are not run here)."""

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.slow  # a Sphinx build of every page (10 s): CI's full suite runs it, the inner loop need not
def test_docs_build_without_warnings(tmp_path):
    pytest.importorskip("sphinx_gallery")
    pytest.importorskip("myst_parser")
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    command += ["-D", "sphinx_gallery_conf.plot_gallery=0", "-d", str(tmp_path / "doctrees")]
    done = subprocess.run(
        [*command, os.path.join(ROOT, "docs"), str(tmp_path / "html")], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-3000:]
    for page in ("index.html", "api.html", "output.html", "paraview.html", "gallery/index.html"):
        assert (tmp_path / "html" / page).is_file(), page
    api = (tmp_path / "html" / "api.html").read_text(encoding="utf-8")
    for name in ("pfemkit.derive", "pfemkit.simulate", "BoundaryDetector", "ContactModel", "Refiner", "Remesher"):
        assert name in api, name
