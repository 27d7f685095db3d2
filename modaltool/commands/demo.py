"""``modaltool demo``: the whole drum-brake campaign on the bundled fixtures, start to finish."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..campaign import FIXTURE_VARIANTS, write_fixture

NAME = "demo"
HELP = "run the whole campaign on the bundled drum-brake fixtures (fit, MAC, squeal prediction, map, design, report)"
DESCRIPTION = """Run the whole campaign on the bundled drum-brake fixtures, exactly as the single commands do:

  1. fit      the released brake (0 MPa, two references) and the applied brake (0.6 MPa, 1 % noise)
  2. mac      AutoMAC at 0.6 MPa, the coupling pair, cross-MAC against 0 MPa
  3. predict-squeal  fit k1, k2, c1, c2 to the pair, CEA (mu_c, squeal frequency), transients
  4. map cop  centre-of-pressure stability map at the worst-case mu
  5. design   what to change for stability at the worst-case mu
  6. report   one self-contained HTML file with every table and figure

Ends with the predicted squeal frequency, mu_c, the design guidance and the paths of the figures.
The fixtures are read from the repository's fixtures/ folder; when modaltool is installed
without it, the same files are regenerated (bit-identical, seeded) into WORKSPACE/fixtures/."""

#: The two fixture files the demo fits: released (two references resolve the doublets) and applied (noisy).
RELEASED_FILE = "drum_0MPa_2ref.uff"
APPLIED_FILE = "drum_0.6MPa_2ref_noisy.uff"
BUNDLED = Path(__file__).resolve().parents[2] / "fixtures"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fixtures", metavar="DIR", default=None, help=f"folder with {RELEASED_FILE} and {APPLIED_FILE} (default: the bundled fixtures)")
    parser.add_argument("--worst-mu", type=float, default=0.5, help="worst-case friction coefficient for the map and the design table, ratio (default 0.5, the top of the paper's range)")
    parser.add_argument("--mu", default="0.23,0.43,0.5", help="friction coefficients checked by predict-squeal, ratio (default: the measured 0.23, 0.43 and the worst case 0.5)")


def _fixture_folder(requested: str | None, workspace: Path, console) -> Path:
    if requested is not None:
        return Path(requested)
    if (BUNDLED / RELEASED_FILE).is_file() and (BUNDLED / APPLIED_FILE).is_file():
        return BUNDLED
    folder = workspace / "fixtures"
    console.echo(f"bundled fixtures not found; regenerating them into {folder}")
    for variant in FIXTURE_VARIANTS:
        if variant.file_name in (RELEASED_FILE, APPLIED_FILE) and not (folder / variant.file_name).is_file():
            write_fixture(variant, folder)
    return folder


def _describe_change(change: dict) -> str:
    if change["required"] is None:
        return f"{change['lever']}: cannot stabilise within the searched range"
    if change["variable"] == "zeta":
        return f"{change['lever']}: damping ratio {100 * change['required']:.2f} % on both modes"
    return (
        f"{change['lever']}: x {change['factor']:.3f} ({change['present']:.4g} -> {change['required']:.4g}), "
        f"mode gap at mu = 0 then {change['frequency_gap_hz']:.0f} Hz"
    )


def run(args: argparse.Namespace, console) -> dict:
    from ..cli import run_command

    workspace = Path(args.workspace)
    fixtures = _fixture_folder(args.fixtures, workspace, console)
    common = ["--workspace", str(workspace)] + (["--svg"] if args.svg else []) + (["--quiet"] if args.quiet else [])
    worst = f"{args.worst_mu:g}"
    steps = [
        ("fit 0 MPa", ["fit", str(fixtures / RELEASED_FILE), "--pressure", "0MPa"]),
        ("fit 0.6 MPa", ["fit", str(fixtures / APPLIED_FILE), "--pressure", "0.6MPa"]),
        ("mac", ["mac", "--pressure", "0.6MPa", "--against", "0MPa"]),
        ("predict-squeal", ["predict-squeal", "--pressure", "0.6MPa", "--mu", args.mu]),
        ("map", ["map", "cop", "--from-workspace", "--pressure", "0.6MPa", "--mu", worst]),
        ("design", ["design", "--from-workspace", "--pressure", "0.6MPa", "--mu", worst]),
        ("report", ["report"]),
    ]
    results: dict[str, dict] = {}
    for title, argv in steps:
        console.echo("")
        console.echo(f"== modaltool {' '.join(argv)}")
        results[title] = run_command(argv + common, console)

    predict = results["predict-squeal"]
    pair = results["mac"]["pair"]
    critical = predict["critical_friction"]
    design = results["design"]
    figures = sorted(str(p) for p in workspace.rglob("*.png"))
    console.echo("")
    console.echo("== summary")
    console.echo(
        f"coupling pair (0.6 MPa): {pair['mode_frequencies_hz'][0]:.1f} Hz and {pair['mode_frequencies_hz'][1]:.1f} Hz, MAC {100 * pair['mac']:.1f} %"
    )
    if critical is None:
        console.echo(f"the fitted model is stable over mu {predict['mu_range'][0]:g}-{predict['mu_range'][1]:g}: no squeal predicted")
    else:
        console.echo(f"critical friction coefficient mu_c = {critical['mu_c']:.4f}")
        console.echo(f"predicted squeal frequency {predict['squeal_frequency_hz']:.1f} Hz")
    for row in predict["at_mu"]:
        verdict = "SQUEALS" if row["squeals"] else "stable"
        console.echo(f"  mu = {row['mu']:g}: {verdict} (margin mu - mu_c = {row['margin_mu']:+.3f})")
    console.echo(f"design guidance at mu = {worst} (each lever on its own):")
    for change in design["changes"]:
        console.echo(f"  {_describe_change(change)}")
    console.echo(f"report: {results['report']['report']}")
    console.echo(f"{len(figures)} figures in {workspace}:")
    for path in figures:
        console.echo(f"  {path}")
    return {
        "workspace": str(workspace),
        "fixtures": str(fixtures),
        "coupling_pair_hz": pair["mode_frequencies_hz"],
        "mu_c": None if critical is None else critical["mu_c"],
        "squeal_frequency_hz": predict["squeal_frequency_hz"],
        "design": design["changes"],
        "report": results["report"]["report"],
        "figures": figures,
        "steps": results,
    }
