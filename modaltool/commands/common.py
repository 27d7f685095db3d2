"""What every sub-command shares: common options, console output, progress bars, arg types."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Iterable, Iterator, TypeVar

from ..errors import ParameterError
from ..units import format_pressure, parse_pressure
from ..workspace import DEFAULT_WORKSPACE

T = TypeVar("T")


def add_common_arguments(parser: argparse.ArgumentParser) -> None:
    """Options every command takes: ``--json``, ``--workspace``, ``--svg``, ``--quiet``, ``--debug``."""
    g = parser.add_argument_group("common options")
    g.add_argument("--json", action="store_true", help="print one JSON object on stdout (human text goes to stderr)")
    g.add_argument(
        "--workspace",
        metavar="DIR",
        default=os.environ.get("MODALTOOL_WORKSPACE", DEFAULT_WORKSPACE),
        help=f"folder holding results between commands (default: $MODALTOOL_WORKSPACE or ./{DEFAULT_WORKSPACE})",
    )
    g.add_argument("--svg", action="store_true", help="write every figure as SVG too, beside the PNG")
    g.add_argument("--quiet", action="store_true", help="no progress bars")
    g.add_argument("--debug", action="store_true", help="show the Python traceback of an internal error")


def save_figures(args: argparse.Namespace, fig, path) -> list[str]:
    """Write ``fig`` as PNG at ``path`` (and SVG with ``--svg``); the paths written, as text."""
    from ..plots import save_figure

    return [str(p) for p in save_figure(fig, path, svg=args.svg)]


def pressure_arg(text: str) -> float:
    """argparse type: a line pressure with unit (``0.6MPa``, ``600kPa``, ``6bar``, ``87psi``) -> Pa."""
    try:
        return parse_pressure(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _interval(text: str, name: str, form: str) -> tuple[float, float]:
    try:
        low, high = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name} {text!r} must be {form}") from None
    if not 0 <= low < high:
        raise argparse.ArgumentTypeError(f"{name} {text!r}: need 0 <= LOW < HIGH")
    return low, high


def band_arg(text: str) -> tuple[float, float]:
    """argparse type: a frequency band ``LOW:HIGH`` in Hz."""
    return _interval(text, "band", "LOW:HIGH in Hz, e.g. 1000:5200")


def mu_range_arg(text: str) -> tuple[float, float]:
    """argparse type: a friction-coefficient range ``LOW:HIGH`` (dimensionless), e.g. ``0:1``."""
    return _interval(text, "mu range", "LOW:HIGH, e.g. 0:1")


def floats_arg(text: str) -> list[float]:
    """argparse type: comma-separated numbers, e.g. ``1904,2414``."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be comma-separated numbers, e.g. 1904,2414") from None
    if not values:
        raise argparse.ArgumentTypeError("give at least one number")
    return values


def progress_enabled(quiet: bool = False) -> bool:
    """Progress bars only for a person at a terminal: not in CI, not into a pipe, not with --quiet."""
    return not quiet and not os.environ.get("CI") and sys.stderr.isatty()


class Console:
    """Human output of a command: stdout normally, stderr in ``--json`` mode.

    The library below the CLI never prints; commands talk to the user only through this.
    """

    def __init__(self, json_mode: bool = False, quiet: bool = False):
        self.json_mode = json_mode
        self.quiet = quiet

    @property
    def _out(self):
        return sys.stderr if self.json_mode else sys.stdout

    def echo(self, text: str = "") -> None:
        """A line of the human-readable report."""
        print(text, file=self._out)

    def warn(self, text: str) -> None:
        print(f"modaltool: warning: {text}", file=sys.stderr)

    def error(self, text: str) -> None:
        print(f"modaltool: error: {text}", file=sys.stderr)

    def pressure(self, pressure_pa: float | None) -> None:
        """Echo the condition's pressure as understood (``condition: 0.599848MPa (599848 Pa)``); nothing when None."""
        if pressure_pa is not None:
            self.echo(f"condition: {format_pressure(pressure_pa)} ({pressure_pa:.0f} Pa)")

    def progress(self, iterable: Iterable[T] | None = None, total: int | None = None, desc: str = "") -> Iterator[T]:
        """A tqdm bar on stderr, silenced in CI, in pipes and with ``--quiet``."""
        from tqdm import tqdm

        return tqdm(iterable, total=total, desc=desc, disable=not progress_enabled(self.quiet), file=sys.stderr, leave=False)

    def progress_callback(self, desc: str):
        """A ``(callback(done, total), bar)`` pair for library functions that report progress; close the bar after."""
        bar = self.progress(None, total=1, desc=desc)

        def callback(done: int, total: int) -> None:
            bar.total = total
            bar.n = done
            bar.refresh()

        return callback, bar
