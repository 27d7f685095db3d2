"""HTML report: content from a prepared workspace, and rendering in a real headless browser."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile

import numpy as np
import pytest

from modaltool import Condition, DOF, ModalModel, WorkspaceError
from modaltool.cli import main
from modaltool.plots import new_figure, save_figure
from modaltool.report import build_report
from modaltool.workspace import Workspace


def prepared_workspace(root) -> Workspace:
    ws = Workspace(root)
    model = ModalModel(
        natural_frequencies_hz=[1904.0, 2414.0],
        damping_ratios=[0.0608, 0.0474],
        mode_shapes=np.eye(3)[:, :2],
        dofs=[DOF(i + 1, 1) for i in range(3)],
        mpc=[0.99, 0.97],
        condition=Condition(6e5, "applied"),
    )
    ws.save_modal_model(model)
    fig = new_figure(4, 3)
    fig.add_subplot().plot([0, 1], [1, 0])
    save_figure(fig, ws.condition_dir(model.condition) / "mac.png")
    save_figure(fig, ws.path("squeal", "0.6MPa", "root_locus.png"))
    ws.save_record(model.condition, "pair", {"mode_frequencies_hz": [1904.0, 2414.0], "mac": 0.695})
    return ws


def test_report_holds_modes_records_and_figures(tmp_path):
    text = build_report(prepared_workspace(tmp_path / "ws"))
    assert "Condition 0.6MPa" in text and "1904.00" in text and "6.080" in text
    assert "mode frequencies hz" not in text and "mode_frequencies_hz" in text
    assert len(re.findall(r'src="data:image/png;base64,', text)) == 2
    assert "Squeal prediction: squeal/0.6MPa" in text
    assert "http://" not in text and "https://" not in text  # offline: nothing fetched


def test_report_refuses_empty_or_missing_workspace(tmp_path):
    with pytest.raises(WorkspaceError, match="does not exist"):
        build_report(Workspace(tmp_path / "nope"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(WorkspaceError, match="holds no results"):
        build_report(Workspace(tmp_path / "empty"))


def test_report_cli_writes_file_atomically(tmp_path, capsys):
    prepared_workspace(tmp_path / "ws")
    out = tmp_path / "r.html"
    assert main(["report", "--workspace", str(tmp_path / "ws"), "-o", str(out), "--json"]) == 0
    assert out.read_text().startswith("<!DOCTYPE html>")
    assert not list(tmp_path.glob(".r.*"))
    assert main(["report", "--workspace", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (.ci/run installs Debian's chromium when it can)")
def test_report_renders_in_headless_chromium(tmp_path):
    ws = prepared_workspace(tmp_path / "ws")
    page = tmp_path / "report.html"
    page.write_text(build_report(ws))
    cmd = [
        CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={tempfile.mkdtemp()}", "--dump-dom", page.as_uri(),
    ]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    assert 'data-figures="2"' in dom
    assert 'data-broken-figures="0"' in dom
    assert 'data-errors="0"' in dom
