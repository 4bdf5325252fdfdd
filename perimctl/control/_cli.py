"""The ``perimctl design`` command: design and verify a tracking controller.

Two forms (with neither ``--vd/--wd`` nor ``--model``: the thesis's unicycle, ``--model
unicycle`` with its defaults, the thesis's limits 0.5 m/s and pi/8 rad/s):

* ``perimctl design --vd V --wd W [--xi --wn]``: the thesis's unicycle controller at one
  operating point (Eq. 3.21-3.22), verified with python-control;
* ``perimctl design --model unicycle|drone|car [model parameters] [--xi --wn ...]``: the
  design pipeline (:mod:`perimctl.control.design`) over the envelope of reference speeds and
  curvatures: gains, poles, margins and a ``checks`` object of named booleans.

Exit code 0 if every check passes, 1 if one fails, 2 for invalid parameters (one line).

Every model parameter and envelope option has a finite range (shown by ``--help``; the
model parameters' are :data:`perimctl.control.design.MODEL_BOUNDS`), checked before the
design; an error names the option (``--v-max``, ``--nodes``, ...). A numerical failure
inside the design (a singular matrix, an overflow, a model not controllable at an extreme
of the envelope) is one line naming the options given, never a traceback or a warning.
The simulated decay check takes bounded time at any envelope within those ranges (see
:meth:`perimctl.control.design.TrackingDesign.simulate_decay`); the damping it can resolve,
``--xi >= 0.0095``, is checked before the design unless ``--no-simulate`` is given.

Examples
--------
>>> from perimctl.cli import main
>>> main(["design", "--xi", "0.7", "--wn", "1.0", "--vd", "0.4", "--wd", "0.1", "--json"])
... # doctest: +ELLIPSIS
{"xi": 0.7, "wn": 1.0, "vd": 0.4, "wd": 0.1, "k1": 1.4, "k2": 2.475..., "k3": 1.4, ...}
0
>>> main(["design", "--model", "drone", "--v-max", "-1"])  # (stderr: one line naming --v-max)
2
"""

from __future__ import annotations

import argparse
import json
import math
import warnings
from typing import Any

__all__ = ["register"]

#: ``--option`` -> (model parameter, help with the default of each model that has it)
_MODEL_OPTIONS = {
    "--v-max": ("v_max", "top speed (m/s), in [0.001, 1000] [all models: 0.5]"),
    "--w-max": ("w_max", "unicycle: turn-rate limit (rad/s), in [0.001, 100] [pi/8]"),
    "--lag": ("lag", "drone: velocity time constant (s), 0 for none or in [0.001, 10] [0]"),
    "--wheelbase": ("wheelbase", "car: wheelbase (m), in [0.01, 10] [0.3]"),
    "--steer-max": ("steer_max", "car: steering-angle limit (rad), in [0.01, 1.5] [0.6]"),
    "--steer-rate-max": (
        "steer_rate_max", "car: steering-rate limit (rad/s), in [0.001, 100] [1.5]"
    ),
}

#: parameter of :func:`~perimctl.control.design.design_tracking` -> its ``--option``
_ENVELOPE_OPTIONS = {
    "xi": "--xi",
    "wn": "--wn",
    "s_min": "--s-min",
    "s_max": "--s-max",
    "kappa_max": "--kappa-max",
    "n_s": "--nodes",
    "n_kappa": "--nodes",
}

#: what a numerical failure inside the design can raise (beside a warning made an error)
#: (a TypeError or LookupError: a solver handed an empty or non-finite trajectory)
_NUMERICAL = (ArithmeticError, LookupError, RuntimeError, TypeError, ValueError, Warning)


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``design`` command to the ``perimctl`` parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The ``design`` sub-parser (its ``func`` default runs the command).
    """
    p = subparsers.add_parser(
        "design",
        help="design a tracking controller and verify it (Sec. 3.3.4; any vehicle model)",
        description=(
            "With no --vd/--wd and no --model: the thesis's unicycle (0.5 m/s, pi/8 rad/s) "
            "over its envelope, as --model unicycle. "
            "With --vd/--wd: the gains k1, k2, k3 of the thesis's unicycle (Eq. 3.21-3.22, "
            "signed v_d) at that operating point, verified with python-control "
            "(eigenvalues, ct.place, ct.damp, margin, Lyapunov). With --model: the design "
            "pipeline for that vehicle over the envelope of reference speeds [--s-min, v_max] "
            "and curvatures [-kappa_max, kappa_max]: gains, poles, margins and checks. "
            "Exit code 0 if every check passes, 1 if one fails, 2 for invalid parameters."
        ),
    )
    p.add_argument(
        "--xi", type=float, default=0.7,
        help="damping ratio in (0, 1); with --model and the simulated check, >= 0.0095 [0.7]",
    )  # fmt: skip
    p.add_argument(
        "--wn", type=float, default=1.0, help="natural frequency in [0.01, 100] rad/s [1.0]"
    )
    p.add_argument(
        "--vd", type=float, help="unicycle point: feed-forward v_d (m/s), 1e-3 <= |v_d| <= 100"
    )
    p.add_argument("--wd", type=float, help="unicycle point: feed-forward w_d (rad/s), < wn")
    p.add_argument(
        "--model", choices=("unicycle", "drone", "car"), help="design over the envelope"
    )
    for opt, (_, text) in _MODEL_OPTIONS.items():
        p.add_argument(opt, type=float, default=None, help=text)
    p.add_argument(
        "--s-min", type=float, default=0.05,
        help="lowest reference speed (m/s), in [0.001, s_max) [0.05]",
    )  # fmt: skip
    p.add_argument(
        "--s-max", type=float, default=None,
        help="highest reference speed (m/s), in (s_min, v_max] [v_max]",
    )  # fmt: skip
    p.add_argument(
        "--kappa-max", type=float, default=0.5,
        help="largest path curvature (1/m), in [0, 100] [0.5]",
    )  # fmt: skip
    p.add_argument(
        "--nodes", type=int, default=9, help="schedule nodes per axis, in [2, 101] [9]"
    )
    p.add_argument("--no-simulate", action="store_true", help="skip the simulated decay check")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)
    return p


def _run(args: argparse.Namespace) -> int:
    from .gains import ControlDesignError

    if args.model is None:
        given = [o for o, (k, _) in _MODEL_OPTIONS.items() if getattr(args, k) is not None]
        if given:
            raise ControlDesignError(given[0], "needs --model")
        if args.vd is None and args.wd is None:
            args.model = "unicycle"  # the thesis's controller over its whole envelope
            return _run_model(args)
        if args.vd is None or args.wd is None:
            raise ControlDesignError("--vd/--wd", "give both (or --model for an envelope design)")
        return _run_point(args)
    if args.vd is not None or args.wd is not None:
        raise ControlDesignError("--vd/--wd", "apply without --model only (one operating point)")
    return _run_model(args)


def _run_point(args: argparse.Namespace) -> int:
    from .verify import verify_design

    result = verify_design(xi=args.xi, wn=args.wn, vd=args.vd, wd=args.wd)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(result.summary())
    return 0 if result.passed else 1


def _given_options(args: argparse.Namespace) -> list[str]:
    """The model and envelope options given with a value other than their default."""
    given = [o for o, (k, _) in _MODEL_OPTIONS.items() if getattr(args, k) is not None]
    defaults = {"--xi": 0.7, "--wn": 1.0, "--s-min": 0.05, "--kappa-max": 0.5, "--nodes": 9}
    for opt in ("--xi", "--wn", "--s-min", "--s-max", "--kappa-max", "--nodes"):
        value = getattr(args, opt[2:].replace("-", "_"))
        if value is not None and value != defaults.get(opt):
            given.append(opt)
    return given


def _design_and_verify(args: argparse.Namespace) -> tuple[Any, Any, Any, dict[str, Any]]:
    """Model, design, checks and JSON record; input errors name the option at fault.

    Warnings are errors here (nothing is printed), and a numerical failure (a singular
    matrix, an overflow, a mode no input moves at an extreme of the envelope) becomes a
    :class:`~perimctl.control.gains.ControlDesignError` naming the options given.
    """
    from ..errors import PerimctlError
    from .design import design_tracking, model_spec
    from .design.pipeline import _check_decay_resolvable
    from .gains import ControlDesignError

    params = {
        k: getattr(args, k) for k, _ in _MODEL_OPTIONS.values() if getattr(args, k) is not None
    }
    options = {k: o for o, (k, _) in _MODEL_OPTIONS.items()} | _ENVELOPE_OPTIONS
    named = "/".join(_given_options(args)) or f"--model {args.model}"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            spec = model_spec(args.model, **params)
            if not args.no_simulate and 0.0 < args.xi < 1.0:  # (before any work)
                _check_decay_resolvable(args.xi)
            design = design_tracking(
                spec, xi=args.xi, wn=args.wn, s_min=args.s_min, s_max=args.s_max,
                kappa_max=args.kappa_max,
                n_s=args.nodes, n_kappa=args.nodes,
            )  # fmt: skip
            checks = design.verify(simulate=not args.no_simulate)
            out = design.to_dict(checks)
            json.dumps(out, allow_nan=False)  # (a NaN or inf in the record is a failure)
    except ControlDesignError as err:
        if err.field in options:
            raise ControlDesignError(options[err.field], err.problem) from None
        if err.field == "model":
            raise
        # not controllable / no nominal motion at a point of the envelope: name the options
        raise ControlDesignError(named, f"{err.field}: {err.problem}") from None
    except PerimctlError:
        raise
    except _NUMERICAL as err:
        what = str(err).strip().splitlines()[0] if str(err).strip() else ""
        detail = f"{type(err).__name__}: {what}" if what else type(err).__name__
        raise ControlDesignError(
            named,
            f"the {args.model} design fails numerically for these values ({detail[:200]}); "
            "move them toward the defaults",
        ) from None
    return spec, design, checks, out


def _run_model(args: argparse.Namespace) -> int:
    import numpy as np

    spec, design, checks, out = _design_and_verify(args)
    if args.json:
        print(json.dumps(out, allow_nan=False))
    else:
        print(f"model {spec.name}: states {spec.state_names}, inputs {spec.input_names}")
        print(f"envelope s in {out['envelope']['s']} m/s, kappa in {out['envelope']['kappa']} 1/m")
        print(f"gains by {design.how}; nominal motion {design.nominal_motion.how}")
        poles = ", ".join(f"{z.real:+.4f}{z.imag:+.4f}j" for z in design.poles)
        print(f"design poles: {poles}")
        print(f"K at s = {out['gains_at']['s']:g}, kappa = 0:")
        print(np.array2string(np.asarray(out["gains_at"]["K"]), precision=4))
        for k, v in out["margins"].items():
            print(f"  {k:32s} {v}")
        for r in checks.decay_rates:
            print(f"  decay at s={r['s']:g} kappa={r['kappa']:g}: measured {r['measured']:.4f}, "
                  f"design {r['design']:.4f}")  # fmt: skip
        print("checks:")
        for name, ok in checks.checks.items():
            print(f"  {name:28s} {'PASS' if ok else 'FAIL'}")
    return 0 if checks.passed and math.isfinite(checks.pole_error) else 1
