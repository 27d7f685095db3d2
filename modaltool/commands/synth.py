"""``modaltool synth``: FRFs from a modal model file (the fixture generator, for users)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ..campaign import TRUTH_FORMAT, frf_from_modes, truth_modal_model
from ..errors import DimensionError, FileFormatError, ParameterError
from ..frf import DOF, Condition, FRFType, Geometry
from ..modes import ModalModel
from .common import pressure_arg

NAME = "synth"
HELP = "make FRFs (UFF 58 or CSV) from a modal model file"
DESCRIPTION = """\
Synthesize FRFs of a proportionally damped structure from its modes:
H_ij = sum_r phi_ir phi_jr / (w_r^2 - w^2 + 2j zeta_r w_r w), times (jw)^2 for accelerance,
with optional proportional complex noise H (1 + level (n_re + j n_im)/sqrt 2), seeded.

MODEL is one of
  * a campaign ground-truth JSON (fixtures/*.truth.json, "format": "modaltool-campaign-truth/1"):
    frequencies, damping ratios, real mass-normalised shapes at its "dofs", its "sensor_dofs";
  * a UFF file with dataset 55 mode shapes (e.g. fixtures/drum_0.6MPa.modes.uff);
  * a modal_model.json written by 'modaltool fit'.
The shapes are taken as mass-normalised (1/sqrt(kg)); shapes of a fitted model are unit-norm,
so its FRF amplitudes are relative only.

The FRFs are laid out as a roving-hammer test: one FRF per (fixed sensor, model DOF) pair, the
sensors given by --references (default: the truth's sensor DOFs, else the model's first DOF).
OUT's extension picks the format: .uff/.unv (UFF 58, ASCII or --binary 58b) or .csv.
"""

_UFF_SUFFIXES = (".uff", ".unv", ".uf")
MAX_LINES = 1_000_000


def frequency_axis_arg(text: str) -> np.ndarray:
    """argparse type: ``LOW:HIGH:STEP`` in Hz -> evenly spaced axis including both ends."""
    try:
        low, high, step = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--freq {text!r} must be LOW:HIGH:STEP in Hz, e.g. 0:5200:2") from None
    if not (0 <= low < high and step > 0):
        raise argparse.ArgumentTypeError(f"--freq {text!r}: need 0 <= LOW < HIGH and STEP > 0")
    n = (high - low) / step
    if abs(n - round(n)) > 1e-6 * max(1.0, n):
        raise argparse.ArgumentTypeError(f"--freq {text!r}: STEP {step:g} Hz does not divide {high - low:g} Hz")
    if n + 1 > MAX_LINES:
        raise argparse.ArgumentTypeError(f"--freq {text!r} asks for {int(round(n)) + 1} lines; at most {MAX_LINES}")
    return np.linspace(low, high, int(round(n)) + 1)


def dofs_arg(text: str) -> tuple[DOF, ...]:
    """argparse type: comma-separated DOFs, e.g. ``1+X,4+X``."""
    try:
        dofs = tuple(DOF.parse(t) for t in text.split(",") if t.strip())
    except DimensionError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if not dofs:
        raise argparse.ArgumentTypeError("give at least one DOF, e.g. 1+X")
    return dofs


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", type=Path, help="truth JSON, UFF with dataset 55, or modal_model.json")
    parser.add_argument("-o", "--output", metavar="OUT", type=Path, required=True, help="FRF file to write: .uff/.unv or .csv")
    parser.add_argument(
        "--freq", metavar="LOW:HIGH:STEP", type=frequency_axis_arg, default="0:5200:2",
        help="frequency axis in Hz (default 0:5200:2)",
    )
    parser.add_argument(
        "--references", metavar="DOFS", type=dofs_arg, default=None,
        help="fixed sensor DOFs, e.g. 1+X,4+X (default: the truth's sensor DOFs, else the model's first DOF)",
    )
    parser.add_argument("--noise", type=float, default=0.0, help="proportional noise level, ratio (0.01 = 1 %%; default 0)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise generator (default 0)")
    parser.add_argument(
        "--frf-type", default="accelerance", choices=[t.name.lower() for t in FRFType],
        help="FRF kind written: accelerance m/s^2/N (default), mobility m/s/N, receptance m/N",
    )
    parser.add_argument("--pressure", type=pressure_arg, default=None, help="line pressure to record, e.g. 0.6MPa (default: the model's)")
    parser.add_argument("--binary", action="store_true", help="UFF output as binary 58b (exact doubles) instead of ASCII 58")


def read_model(path: Path) -> tuple[ModalModel, Geometry | None]:
    """The modal model in ``path`` and the geometry that comes with it (or None).

    Parameters
    ----------
    path : Path
        Truth JSON, modal_model.json, or UFF with dataset 55 (told by content, not extension).
    """
    from ..io.records import read_file_bytes
    from ..io.uff import geometry_from_datasets, modal_model_from_datasets, read_datasets

    if not path.is_file():
        raise FileFormatError(path, "no such file")
    head = read_file_bytes(path, limit=64).lstrip()
    if not head.startswith(b"{"):
        datasets = read_datasets(path)  # parsed once for the modes and the geometry
        return modal_model_from_datasets(path, datasets), geometry_from_datasets(path, datasets)
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise FileFormatError(path, f"not valid JSON: {exc}") from None
    if not isinstance(record, dict):
        raise FileFormatError(path, "JSON is not an object of a modal model")
    if record.get("format") == TRUTH_FORMAT:
        model = truth_modal_model(record, str(path))
        geo = record.get("geometry") or {}
        try:
            geometry = Geometry(geo["nodes"], geo["coordinates_m"]) if geo else None
        except (KeyError, DimensionError) as exc:
            raise FileFormatError(path, f"truth record geometry is inconsistent: {exc}") from None
        return model, geometry
    if "natural_frequencies_hz" in record and "mode_shapes" in record:
        try:
            return ModalModel.from_dict(record), None
        except (KeyError, TypeError, ValueError) as exc:
            raise FileFormatError(path, f"modal model JSON is inconsistent: {exc}") from None
    raise FileFormatError(
        path, f"JSON is neither a campaign truth record ('format': '{TRUTH_FORMAT}') nor a modal_model.json"
    )


def run(args: argparse.Namespace, console) -> dict:
    from ..io import write_csv_frf, write_uff58

    out = Path(args.output)
    suffix = out.suffix.lower()
    if suffix not in (*_UFF_SUFFIXES, ".csv"):
        raise ParameterError(f"output {out}: unknown format {out.suffix!r}; use .uff, .unv or .csv")
    if out.resolve() == Path(args.model).resolve():
        raise ParameterError(f"output {out} is the model file itself; choose another name")
    if args.noise < 0:
        raise ParameterError(f"--noise {args.noise} must be >= 0 (a ratio: 0.01 = 1 %)")
    model, geometry = read_model(Path(args.model))
    references = args.references or model.reference_dofs or model.dofs[:1]
    pressure = args.pressure if args.pressure is not None else model.condition.pressure_pa
    condition = Condition(pressure, model.condition.label)
    console.pressure(pressure)
    frfs = frf_from_modes(
        np.asarray(args.freq, dtype=float),
        model.natural_frequencies_hz,
        model.damping_ratios,
        model.mode_shapes,
        model.dofs,
        references,
        frf_type=args.frf_type,
        condition=condition,
        geometry=geometry,
        noise=args.noise,
        seed=args.seed,
        source=(f"modaltool synth {args.model}",),
    )
    if suffix == ".csv":
        write_csv_frf(out, frfs)
        file_format = "csv"
    else:
        write_uff58(out, frfs, binary=args.binary)
        file_format = "uff58b" if args.binary else "uff58"
    console.echo(
        f"{out}: {frfs.n_outputs} x {frfs.n_references} {frfs.frf_type.name.lower()} FRFs, "
        f"{frfs.n_frequencies} lines {frfs.frequency_hz[0]:g}-{frfs.frequency_hz[-1]:g} Hz, "
        f"{model.n_modes} modes, noise {100 * args.noise:g} %"
    )
    return {
        "output": str(out),
        "file_format": file_format,
        "model": str(args.model),
        "frf_type": frfs.frf_type.name.lower(),
        "response_dofs": [str(d) for d in frfs.response_dofs],
        "reference_dofs": [str(d) for d in frfs.reference_dofs],
        "n_frequencies": frfs.n_frequencies,
        "frequency_min_hz": float(frfs.frequency_hz[0]),
        "frequency_max_hz": float(frfs.frequency_hz[-1]),
        "frequency_step_hz": frfs.frequency_step_hz,
        "pressure_pa": pressure,
        "noise_level": args.noise,
        "seed": args.seed,
        "modes": model.table(),
    }
