"""What every ``rotor-rub-sim`` subcommand shares: the parameter options (``--params``,
``--set`` with the schema's help), the run options and the list parsers."""
from __future__ import annotations

import argparse

from . import cli_input
from .core.params import apply_overrides, default_params_path, load_params

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3      # the simulation left the finite numbers (core.simulator.DivergenceError)


def _floats(text: str) -> list[float]:
    try:
        return [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated numbers") from None


def _names(text: str) -> tuple[str, ...]:
    return tuple(s.strip() for s in text.split(",") if s.strip())


def _ints(text: str) -> list[int]:
    try:
        return [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated integers") from None


def _load(args) -> dict:
    cli_input.run_options(args)  # bad sample rate / step / mesh / settle: exit 2 before loading
    p = load_params(args.params or default_params_path())
    if getattr(args, "set", None):
        p = apply_overrides(p, args.set)
    return p


def params_help() -> str:
    """The model parameters ``--set`` accepts, one line each, from the schema."""
    from .core.params import MODEL_SCHEMA, CONTAINERS
    from .core.schema import describe
    lines = ["model parameters (--set PATH=VALUE; * is "
             + ", ".join(f"{k}: {'/'.join(v) if isinstance(v, tuple) else f'0..{v - 1}'}"
                         for k, v in CONTAINERS.items()) + "):"]
    lines += [f"  {spec.path:<40} {describe(spec)}" for spec in MODEL_SCHEMA]
    return "\n".join(lines)


def _add_params_args(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--params", help="parameter YAML (default: the shipped calibrated.yaml)")
    sp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a parameter by its dotted path, e.g. "
                         "contact.coating.youngs_modulus=1e11 (repeatable; paths, units "
                         "and ranges below)")
    sp.formatter_class = argparse.RawDescriptionHelpFormatter
    sp.epilog = params_help()
    sp.add_argument("--elements-per-segment", type=int, default=1,
                    help="mesh refinement: shaft elements per segment (default 1, the paper's mesh)")


def _add_run_args(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--workers", type=int, default=None,
                    help="worker processes (default: all cores; 1 = in this process)")
    sp.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    sp.add_argument("--restart", action="store_true",
                    help="discard the checkpoint of an interrupted run instead of resuming")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    sp.add_argument("--json", action="store_true")
