"""``python -m linkage_rs workspace --a 60 --c 3 --l2 62``: the CLI's main job from Python.

Same flags, defaults and output as ``linkage workspace`` (degrees and mm at this edge): a bad flag value
is a usage error (exit code 2, naming the flag); an error of the model prints ``error: ...`` on stderr
and exits with 1.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

from . import Design, LinkageError, evaluate_workspace

_PRESETS = ("paper-1", "paper-2", "paper-3", "paper-fig4")


def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{v} is not finite")
    return v


def _positive_mm(text: str) -> float:
    v = _number(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{v} must be > 0 mm")
    return v


def _non_negative_mm(text: str) -> float:
    v = _number(text)
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"{v} must be >= 0 mm")
    return v


def _positive_degrees(text: str) -> float:
    v = _number(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{v} must be > 0 degrees")
    return v


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m linkage_rs",
        description="Kinematics and optimal design of two-servo parallel ankle/hip linkages (2-RSU + U). "
        "Angles in degrees, lengths in millimetres.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    ws = sub.add_parser("workspace", help="Workspace ratio W and cost eta of a design over a grid of foot poses.")
    ws.add_argument("--design", choices=_PRESETS, help="a named design of the paper (instead of --a/--c/--l2)")
    ws.add_argument("--a", type=_positive_mm, help="foot-joint height A, mm")
    ws.add_argument("--c", type=_non_negative_mm, help="crank offset C, mm (crank radius A + C)")
    ws.add_argument("--l2", type=_positive_mm, help="rod length L2, mm")
    ws.add_argument("--b", type=_positive_mm, default=68.4, help="half-spacing B of the two chains, mm (default 68.4)")
    ws.add_argument("--joint-limit", type=_positive_degrees, default=21.0, help="spherical-joint travel, degrees (default 21)")
    ws.add_argument("--range", type=_positive_degrees, default=25.0, help="half-width of the grid, degrees (default 25)")
    ws.add_argument("--step", type=_positive_degrees, default=0.5, help="grid step, degrees (default 0.5)")
    ws.add_argument("--json", action="store_true", help="one JSON object on stdout instead of the text summary")
    return parser


def _fmt(v: float) -> str:
    """Numbers as the Rust CLI prints them (shortest round-trip form, no trailing '.0')."""
    return repr(int(v)) if float(v).is_integer() and abs(v) < 1e16 else repr(v)


def _workspace(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    given = [name for name in ("a", "c", "l2") if getattr(args, name) is not None]
    if args.design is not None:
        if given:
            parser.error(f"--design cannot be used with --{given[0]}")
        design = Design.preset(args.design)
    else:
        missing = [f"--{name}" for name in ("a", "c", "l2") if getattr(args, name) is None]
        if missing:
            parser.error(f"the following arguments are required: {', '.join(missing)} (or --design)")
        design = Design(args.a, args.c, args.l2, b=args.b)
    ws = evaluate_workspace(design, args.range, args.step, args.joint_limit, maps=False)
    if args.json:
        # The CLI's schema, from the one place that builds it. JSON has no infinity: a singular valid pose's
        # eta is null, as serde_json writes it.
        out = ws.to_dict()
        if out["eta"] is not None and not math.isfinite(out["eta"]):
            out["eta"] = None
        print(json.dumps(out))
        return
    n1, n2 = len(ws.phi1), len(ws.phi2)
    print(f"design    A = {_fmt(design.a)} mm, B = {_fmt(design.b)} mm, C = {_fmt(design.c)} mm, L2 = {_fmt(design.l2)} mm")
    print(
        f"grid      phi1, phi2 in [-{_fmt(args.range)}, {_fmt(args.range)}] deg, step {_fmt(args.step)} deg "
        f"({n1} x {n2} = {ws.n_total} poses); joint limit {_fmt(args.joint_limit)} deg"
    )
    print(f"real IK   {ws.n_real} of {ws.n_total} poses")
    print(f"valid     {ws.n_valid} of {ws.n_total} poses (real IK, all four spherical joints within the limit)")
    print(f"W         {ws.w:.4f}")
    if ws.eta is None:
        print("eta       undefined (no valid pose)")
    else:
        print(f"eta       {ws.eta:.4f}  (mean torque ratio over the valid poses; lower is better)")


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "workspace":
            _workspace(parser, args)
    except LinkageError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
