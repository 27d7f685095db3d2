"""A self-contained HTML report of a workspace: conditions, modes, MAC, squeal prediction, studies.

Everything is embedded (figures as base64 PNG data URIs, inline CSS), so the single file opens
offline, can be mailed, and prints. The page checks itself on load: it counts figures that
failed to decode and script errors into ``data-`` attributes of ``<body>``, which the browser
test reads.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
from pathlib import Path

from .errors import WorkspaceError
from .workspace import MODAL_MODEL_FILE, Workspace

#: Known figures in display order, with the caption a test engineer reads.
FIGURE_TITLES: dict[str, str] = {
    "stabilization.png": "Stabilization diagram",
    "synthesis.png": "Measured vs synthesized FRFs",
    "mode_shapes.png": "Mode shapes",
    "mac.png": "AutoMAC",
    "mac_bars.png": "AutoMAC (bars)",
    "crossmac.png": "Cross-MAC between conditions",
    "root_locus.png": "Root locus (complex eigenvalues vs friction coefficient)",
    "transient.png": "Non-linear transient",
}

_CSS = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
h1 { border-bottom: 3px solid #345; } h2 { border-bottom: 1px solid #aab; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
td, th { border: 1px solid #ccd; padding: 0.25em 0.6em; text-align: right; }
th { background: #eef; } td.k { text-align: left; font-weight: 600; }
figure { margin: 1em 0; page-break-inside: avoid; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
.meta { color: #666; font-size: 0.9em; }
@media print { body { margin: 0; max-width: none; } h2 { page-break-before: auto; } }
"""

_CHECK_SCRIPT = """
<script>
window.__errors = [];
window.addEventListener('error', function (e) { window.__errors.push(String(e.message || e)); });
window.addEventListener('load', function () {
  var imgs = document.images, bad = 0;
  for (var i = 0; i < imgs.length; i++) { if (!imgs[i].complete || imgs[i].naturalWidth === 0) bad++; }
  document.body.setAttribute('data-figures', String(imgs.length));
  document.body.setAttribute('data-broken-figures', String(bad));
  document.body.setAttribute('data-errors', String(window.__errors.length));
});
</script>
"""


def _esc(value: object) -> str:
    return html.escape(str(value))


def _figure(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    title = FIGURE_TITLES.get(path.name, path.stem.replace("_", " "))
    return (
        f'<figure><img alt="{_esc(title)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{_esc(title)} &mdash; <code>{_esc(path.name)}</code></figcaption></figure>"
    )


def _figures_in(folder: Path) -> str:
    if not folder.is_dir():
        return ""
    pngs = sorted(folder.glob("*.png"), key=lambda p: (list(FIGURE_TITLES).index(p.name) if p.name in FIGURE_TITLES else 99, p.name))
    return "".join(_figure(p) for p in pngs)


def _scalar_table(record: dict, title: str = "") -> str:
    """Top-level scalars (and short lists of scalars) of a JSON record as a key/value table."""
    rows = []
    for key, value in record.items():
        if isinstance(value, (list, tuple)) and len(value) <= 8 and all(not isinstance(v, (dict, list)) for v in value):
            value = ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value)
        elif isinstance(value, float):
            value = f"{value:.6g}"
        elif isinstance(value, (dict, list)):
            continue
        rows.append(f'<tr><td class="k">{_esc(key)}</td><td>{_esc(value)}</td></tr>')
    if not rows:
        return ""
    caption = f"<caption>{_esc(title)}</caption>" if title else ""
    return f"<table>{caption}{''.join(rows)}</table>"


def _modes_table(model: dict) -> str:
    freqs = model["natural_frequencies_hz"]
    zetas = model["damping_ratios"]
    mpc = model.get("mpc") or [None] * len(freqs)
    mpd = model.get("mpd_deg") or [None] * len(freqs)
    rows = "".join(
        f"<tr><td>{r + 1}</td><td>{f:.2f}</td><td>{100 * z:.3f}</td>"
        f"<td>{'' if c is None else f'{c:.3f}'}</td><td>{'' if d is None else f'{d:.1f}'}</td></tr>"
        for r, (f, z, c, d) in enumerate(zip(freqs, zetas, mpc, mpd))
    )
    return (
        "<table><tr><th>mode</th><th>frequency (Hz)</th><th>damping (%)</th><th>MPC</th><th>MPD (deg)</th></tr>"
        f"{rows}</table>"
    )


def _mac_table(csv_path: Path) -> str:
    import pandas as pd

    frame = pd.read_csv(csv_path, index_col=0)
    head = "".join(f"<th>{_esc(c)}</th>" for c in frame.columns)
    body = "".join(
        f"<tr><th>{_esc(idx)}</th>" + "".join(f"<td>{v:.1f}</td>" if isinstance(v, float) else f"<td>{_esc(v)}</td>" for v in row) + "</tr>"
        for idx, row in zip(frame.index, frame.itertuples(index=False))
    )
    return f"<table><tr><th></th>{head}</tr>{body}</table>"


def _json_records(folder: Path, skip: tuple[str, ...] = ()) -> str:
    out = []
    for file in sorted(folder.glob("*.json")):
        if file.name in skip:
            continue
        try:
            record = json.loads(file.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise WorkspaceError(f"{file}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
        if isinstance(record, dict):
            out.append(_scalar_table(record, file.stem.replace("_", " ")))
    return "".join(out)


def build_report(workspace: Workspace, title: str = "modaltool report") -> str:
    """The HTML text of the report of ``workspace``.

    Raises
    ------
    WorkspaceError
        When the workspace does not exist or holds no result at all.
    """
    from . import __version__

    root = workspace.root
    if not root.is_dir():
        raise WorkspaceError(f"workspace {root} does not exist; run 'modaltool demo' or 'modaltool fit' first")
    sections = []
    conditions = workspace.conditions()
    models = {c.key: json.loads((workspace.condition_dir(c) / MODAL_MODEL_FILE).read_text(encoding="utf-8")) for c in conditions}
    if conditions:
        rows = "".join(
            f"<tr><td class='k'>{_esc(c.key)}</td><td>{'' if c.pressure_pa is None else f'{c.pressure_pa:.0f}'}</td>"
            f"<td>{_esc(c.label)}</td><td>{len(models[c.key]['natural_frequencies_hz'])}</td><td>{len(models[c.key]['dofs'])}</td></tr>"
            for c in conditions
        )
        sections.append(
            "<h2>Test conditions</h2><table><tr><th>condition</th><th>line pressure (Pa)</th><th>label</th>"
            f"<th>modes</th><th>DOFs</th></tr>{rows}</table>"
        )
    for c in conditions:
        folder = workspace.condition_dir(c)
        model = models[c.key]
        parts = [f"<h2>Condition {_esc(c.key)}</h2>", "<h3>Modes</h3>", _modes_table(model)]
        if (folder / "mac.csv").is_file():
            parts += ["<h3>AutoMAC (%)</h3>", _mac_table(folder / "mac.csv")]
        if (folder / "crossmac.csv").is_file():
            parts += ["<h3>Cross-MAC (%)</h3>", _mac_table(folder / "crossmac.csv")]
        parts.append(_json_records(folder, skip=(MODAL_MODEL_FILE,)))
        parts.append(_figures_in(folder))
        sections.append("".join(parts))
    for group, heading in (("squeal", "Squeal prediction"), ("studies", "Parametric studies and design")):
        base = root / group
        if not base.is_dir():
            continue
        for folder in sorted(p for p in [base, *base.rglob("*")] if p.is_dir()):
            figs = _figures_in(folder)
            records = _json_records(folder)
            if figs or records:
                name = folder.relative_to(root).as_posix()
                sections.append(f"<h2>{_esc(heading)}: {_esc(name)}</h2>{records}{figs}")
    if not sections:
        raise WorkspaceError(f"workspace {root} holds no results yet; run 'modaltool demo' or 'modaltool fit' first")
    stamp = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{_esc(title)}</title><style>{_CSS}</style>{_CHECK_SCRIPT}</head><body>"
        f"<h1>{_esc(title)}</h1><p class='meta'>modaltool {__version__} &middot; workspace <code>{_esc(root)}</code>"
        f" &middot; {stamp}</p>{''.join(sections)}</body></html>\n"
    )
