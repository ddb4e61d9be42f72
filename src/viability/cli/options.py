"""Shared pieces of the commands: joint-limit and period options, one-line errors, strict JSON.

Every bad input a command meets ends as one line ``Error: …`` on stderr and exit status 2:
:class:`InputError` is that error; :func:`joint_limit_options` also turns a float overflow or
division by zero inside the command into one (naming the limits given), and :func:`emit_json`
refuses to print a non-finite number (strict JSON has none). Every command that takes a
sampling period takes it from :func:`period_option` and checks it with :func:`check_period`
(one message for a bad ``--period`` everywhere).
"""

from __future__ import annotations

import functools
import json
import math
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from viability.errors import LimitsError
from viability.limits import FIELDS, JointLimits

_F = Callable[..., Any]

#: Limit field -> its command-line option.
OPTION: dict[str, str] = {f: "--" + f.replace("_", "-") for f in FIELDS}

_HELP = {"q": ("position", "rad"), "v": ("velocity", "rad/s"), "a": ("acceleration", "rad/s^2")}


def period_option(default: float | None, help: str) -> Callable[[_F], _F]:
    """The ``--period T`` option of every command (a float; check it with :func:`check_period`).

    Args:
        default: The default period [s] (shown in the help), or None.
        help: The option's help text.
    """
    return click.option("--period", type=float, default=default,
                        show_default=default is not None, help=help)


def check_period(period: float | None) -> float | None:
    """``period`` [s] if it is a finite number > 0 (or None), else a usage error (exit 2).

    The library checks the supported range when it builds the sets; the command line checks
    that the option is a period at all, naming the option.
    """
    if period is not None and not (math.isfinite(period) and period > 0):
        raise click.BadParameter(f"period must be a finite number > 0, got {period!r}",
                                 param_hint="'--period'")
    return period


class InputError(click.ClickException):
    """A bad input found while a command runs: printed as ``Error: <message>``, exit status 2."""

    exit_code = 2


def _limit_options(func: _F, required: bool, suffix: str) -> _F:
    for f in reversed(FIELDS):
        kind, unit = _HELP[f[0]]
        upper = f.endswith("max")
        help_ = f"{'Upper' if upper else 'Lower'} {kind} limit [{unit}]{suffix}"
        if not upper:
            help_ += "; else minus the upper one" if suffix else " (default: minus the upper one)"
        func = click.option(OPTION[f], type=float, required=required and upper,
                            help=help_ + ".")(func)
    return _numeric_guard(func)


def joint_limit_options(func: _F) -> _F:
    """Add ``--q-max/--q-min/--v-max/--v-min/--a-max/--a-min`` (lower bounds default to -upper).

    The command is also guarded by the numeric check of the module docstring.
    """
    return _limit_options(func, required=True, suffix="")


def optional_joint_limit_options(func: _F) -> _F:
    """The same six options, all optional: they override limits read from a file."""
    return _limit_options(func, required=False, suffix="; with --from, overrides the file's")


def _given(kwargs: dict[str, Any]) -> str:
    vals = [f"{OPTION[f]} {kwargs[f]:g}" for f in FIELDS if kwargs.get(f) is not None]
    return ", ".join(vals) if vals else "the limits"


def _numeric_guard(func: _F) -> _F:
    """Turn a float overflow / division by zero inside ``func`` into one :class:`InputError`."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("error", category=RuntimeWarning, module="viability")
                return func(*args, **kwargs)
        except (ArithmeticError, RuntimeWarning) as e:
            raise InputError(f"{_given(kwargs)}: out of the range double precision can "
                             f"handle ({e})") from e

    return wrapper


def limits_from_options(q_max: float, q_min: float | None, v_max: float, v_min: float | None,
                        a_max: float, a_min: float | None) -> JointLimits:
    """Build :class:`JointLimits` from CLI values; a bad value is a click usage error (exit 2)."""
    return _checked(lambda: JointLimits.from_bounds(q_max=q_max, v_max=v_max, a_max=a_max,
                                                    q_min=q_min, v_min=v_min, a_min=a_min))


def _checked(build: Callable[[], JointLimits]) -> JointLimits:
    try:
        return build()
    except LimitsError as e:
        msg = str(e)
        name = msg.split(" ", 1)[0]
        raise click.BadParameter(msg, param_hint=f"'{OPTION.get(name, name)}'") from e


def override_limits(base: dict[str, float], **flags: float | None) -> JointLimits:
    """``base`` (the six fields) with every flag that was given replacing its field.

    A bad combination is a usage error naming the flag's option (or the field's).
    """
    fields = {**base, **{f: v for f, v in flags.items() if v is not None}}
    return _checked(lambda: JointLimits.from_dict(fields))


def _nonfinite(obj: Any, path: str = "") -> str | None:
    """Path of the first non-finite float in ``obj`` (dicts, lists, floats), or None."""
    stack: list[tuple[Any, str]] = [(obj, path)]
    while stack:
        x, where = stack.pop()
        if isinstance(x, float) and not math.isfinite(x):
            return f"{where or 'the result'} = {x}"
        if isinstance(x, dict):
            stack.extend((v, f"{where}.{k}" if where else str(k)) for k, v in x.items())
        elif isinstance(x, (list, tuple)):
            stack.extend((v, f"{where}[{i}]") for i, v in enumerate(x))
    return None


def check_finite(obj: Any) -> None:
    """Raise :class:`OverflowError` naming the first non-finite number of ``obj``.

    Inside a command decorated with :func:`joint_limit_options` this becomes one line naming
    the limits given.
    """
    bad = _nonfinite(obj)
    if bad is not None:
        raise OverflowError(f"{bad}")


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one strict JSON document (no ``NaN``/``Infinity``; exit 2 if it has one)."""
    bad = _nonfinite(obj)
    if bad is not None:
        raise InputError(f"cannot write strict JSON: {bad} is not a finite number")
    click.echo(json.dumps(obj, indent=2, allow_nan=False))


def _why(e: OSError) -> str:
    return e.strerror or str(e)


def _make_dir(path: Path, option: str) -> None:
    for above in (path, *path.parents):
        if above.exists():
            if not above.is_dir():
                raise click.BadParameter(f"cannot create directory {path}: {above} is a file",
                                         param_hint=f"'{option}'")
            break
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise click.BadParameter(f"cannot create directory {path}: {_why(e)}",
                                 param_hint=f"'{option}'") from e


def prepare_out_dir(path: Path, option: str = "--out") -> Path:
    """Create the output directory ``path`` and check it takes files; a usage error if not."""
    _make_dir(path, option)
    probe = path / ".viability-write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise click.BadParameter(f"cannot write in {path}: {_why(e)}",
                                 param_hint=f"'{option}'") from e
    return path


def prepare_out_file(path: Path, option: str = "--out") -> Path:
    """Create the parent directory of the output file ``path``; a usage error if it cannot."""
    if path.is_dir():
        raise click.BadParameter(f"{path} is a directory", param_hint=f"'{option}'")
    _make_dir(path.parent, option)
    return path

