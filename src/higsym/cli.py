"""The ``higsym`` command line. Bad input: one line on stderr, exit status 2, nothing written."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from typing import Sequence

from . import __version__
from ._mp import format_number
from ._params import check_choice
from .switching import regime, switching_angle
from .tables import MAX_N


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse would print usage too)
        raise _UsageError(message)


class _UsageError(Exception):
    pass


#: the elements of ``harmonics`` and ``table`` (``--element``) and the options each takes
ELEMENTS = {
    "higs": ("alpha", "omega_h", "k_h"),
    "clegg": ("omega_i",),
    "fore": ("omega_r", "k"),
    "gfore": ("omega_r", "gamma_r", "k"),
    "reset-cglp": ("gamma_r", "omega_c", "ratio_r", "ratio_f"),
    "higs-cglp": ("alpha", "omega_c", "ratio_r", "ratio_f"),
}
_OPTIONAL = {"k": "1", "ratio_r": "10", "ratio_f": "10"}


def _model_args(p: argparse.ArgumentParser, many: bool = False, elements: bool = False) -> None:
    if elements:
        p.add_argument("--element", default="higs",
                       help="higs (default: the fractional-order HIGS: --alpha --omega-h --k-h), clegg (--omega-i), "
                            "fore (--omega-r [--k]), gfore (--omega-r --gamma-r [--k]), reset-cglp (--gamma-r "
                            "--omega-c [--ratio-r --ratio-f]), higs-cglp (--alpha --omega-c [--ratio-r --ratio-f])")
        for name, what in (("omega-i", "the Clegg integrator's gain omega_i > 0"),
                           ("omega-r", "corner frequency omega_r > 0 of FORE/GFORE"),
                           ("gamma-r", "reset ratio, -1 < gamma_r <= 1"), ("k", "gain k > 0 (default 1)"),
                           ("omega-c", "the CgLp's design frequency omega_c > 0 (unit gain there)"),
                           ("ratio-r", "omega_c/omega_r of the CgLp's lag, > 1 (default 10)"),
                           ("ratio-f", "omega_f/omega_c of the CgLp's lead pole, > 1 (default 10)")):
            p.add_argument(f"--{name}", default=None, help=what)
    required = not elements
    p.add_argument("--alpha", required=required, help="fractional order, 0 <= alpha <= 1 (1 is the HIGS)")
    p.add_argument("--omega-h", required=required, help="integrator frequency omega_h > 0")
    p.add_argument("--k-h", required=required, help="gain k_h > 0")
    p.add_argument("--omega", required=True, nargs="+" if many else None,
                   help="input frequency omega > 0 [rad/s]" + (" (one or more)" if many else ""))
    p.add_argument("--dps", type=int, default=None, help="decimal digits (mpmath); default float64")


def _cmd_gamma(ns: argparse.Namespace) -> int:
    g = switching_angle(ns.alpha, ns.omega_h, ns.k_h, ns.omega, dps=ns.dps)
    print(format_number(g, ns.dps))
    r = regime(ns.alpha, ns.omega_h, ns.k_h, ns.omega)
    if r != "integrator-gain":
        print(f"# regime: {r}", file=sys.stderr)
    return 0


def _omegas(ns: argparse.Namespace) -> list:
    return ns.omega if isinstance(ns.omega, list) else [ns.omega]


def _element(ns: argparse.Namespace):
    """The element ``--element`` names, from its options (each checked; options of other elements refused)."""
    kind = check_choice("element", getattr(ns, "element", "higs"), tuple(ELEMENTS))
    wanted = ELEMENTS[kind]
    given = {name: getattr(ns, name, None) for names in ELEMENTS.values() for name in names}
    stray = [name for name, v in given.items() if v is not None and name not in wanted]
    if stray:
        flags = ", ".join("--" + name.replace("_", "-") for name in sorted(set(stray)))
        raise ValueError(f"{flags} do{'es' if len(stray) == 1 else ''} not apply to --element {kind} "
                         f"(it takes {', '.join('--' + w.replace('_', '-') for w in wanted)})")
    values = {}
    for name in wanted:
        v = given[name] if given[name] is not None else _OPTIONAL.get(name)
        if v is None:
            raise ValueError(f"--{name.replace('_', '-')} is required for --element {kind}")
        values[name] = v
    if kind == "higs":
        from .model import FractionalHIGS

        return FractionalHIGS(values["alpha"], values["omega_h"], values["k_h"])
    from ._params import check_finite_scalar

    num = {k: check_finite_scalar(k, v) for k, v in values.items()}
    if kind in ("clegg", "fore", "gfore"):
        from .reset import FORE, GFORE, CleggIntegrator

        if kind == "clegg":
            return CleggIntegrator(num["omega_i"])
        if kind == "fore":
            return FORE(num["omega_r"], num["k"])
        return GFORE(num["omega_r"], num["gamma_r"], num["k"])
    from .cglp import higs_cglp, reset_cglp

    if kind == "reset-cglp":
        return reset_cglp(num["gamma_r"], num["omega_c"], num["ratio_r"], num["ratio_f"])
    return higs_cglp(num["alpha"], num["omega_c"], num["ratio_r"], num["ratio_f"])


def _table(ns: argparse.Namespace):
    from ._params import check_dps, check_integer, check_positive
    from .tables import MAX_N, check_table_work, harmonic_table

    model = _element(ns)  # every parameter checked before the estimate
    check_positive("omega", _omegas(ns))
    n_max = check_integer("n_max", ns.n_max, 1, MAX_N)
    dps = check_dps(ns.dps)
    if dps is not None and getattr(ns, "element", "higs") in ("reset-cglp", "higs-cglp"):
        raise ValueError(f"--dps is not available for --element {ns.element} (a CgLp evaluates in float64)")
    # the budget of harmonic_table, checked here first for the message in the options' spelling
    check_table_work(n_max, len(_omegas(ns)), dps, ns.even, ns.force, flags=True)
    return harmonic_table(model, ns.omega, n_max, dps, ns.even, force=True)


def _cmd_harmonics(ns: argparse.Namespace) -> int:
    csv = _table(ns).to_csv()
    sys.stdout.write("".join(line for line in csv.splitlines(True) if not line.startswith("#")))
    return 0


def _cmd_table(ns: argparse.Namespace) -> int:
    from .tables import FORMATS, format_from_suffix

    if ns.format is not None:  # before any work: nothing is computed for a typo
        check_choice("format", ns.format, FORMATS)
    if ns.output is not None:
        from ._io import check_writable_file

        check_writable_file(ns.output, "-o/--output")  # before any work: nothing is computed for a bad path
        implied = format_from_suffix(ns.output)
        if ns.format is not None and ns.format != implied:
            raise ValueError(f"--format {ns.format} does not match the extension of {ns.output!r} ({implied}); "
                             "drop --format or change the extension")
        ns.format = implied
    ns.format = ns.format or "csv"
    table = _table(ns)
    if ns.output is not None:
        table.write(ns.output, ns.format)
        print(f"wrote {len(table.rows)} rows to {ns.output}", file=sys.stderr)
    else:
        sys.stdout.write(table.render(ns.format))
    return 0


def _cmd_errata(ns: argparse.Namespace) -> int:
    from .symbolic import errata, paper

    check_choice("format", ns.format, errata.FORMATS)
    if ns.label is not None:
        paper.equations(ns.label)
    sys.stdout.write(errata.report(ns.format, ns.label))
    return 0


def _cmd_verify(ns: argparse.Namespace) -> int:
    from .verification import verify

    report = verify(simulator=not ns.quick, fail_fast=False, progress=lambda m: print(m, file=sys.stderr))
    sys.stdout.write(report.table())
    return 0 if report.passed else 1


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``higsym`` command and its subcommands.

    Examples
    --------
    >>> ns = build_parser().parse_args(["gamma", "--alpha", "0.5", "--omega-h", "1", "--k-h", "1", "--omega", "0.1"])
    >>> ns.command, ns.alpha
    ('gamma', '0.5')
    """
    p = _Parser(prog="higsym", description="Frequency-domain analysis of (fractional-order) HIGS.")
    p.add_argument("--version", action="version", version=f"higsym {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    g = sub.add_parser("gamma", help="switching angle gamma (eq. gamma)")
    _model_args(g)
    g.set_defaults(func=_cmd_gamma)
    h = sub.add_parser("harmonics", help="CSV of n, a_n, b_n, |N_n|, phase [deg] (e_hat = 1)")
    _model_args(h, elements=True)
    h.add_argument("--n-max", type=int, required=True, help=f"highest harmonic, 1..{MAX_N}")
    h.add_argument("--even", action="store_true", help="include the (zero) even harmonics")
    h.add_argument("--force", action="store_true", help="start even when the work estimate exceeds the budget")
    h.set_defaults(func=_cmd_harmonics)
    tb = sub.add_parser("table", help="harmonic table with metadata: CSV, JSON or LaTeX (booktabs)")
    _model_args(tb, many=True, elements=True)
    tb.add_argument("--n-max", type=int, required=True, help=f"highest harmonic, 1..{MAX_N}")
    tb.add_argument("--even", action="store_true", help="include the (zero) even harmonics")
    tb.add_argument("--format", default=None,
                    help="csv, json or latex (default: from the -o extension .csv/.json/.tex, else csv)")
    tb.add_argument("-o", "--output", default=None, help="write to this file (atomically) instead of stdout")
    tb.add_argument("--force", action="store_true", help="start even when the work estimate exceeds the budget")
    tb.set_defaults(func=_cmd_table)
    er = sub.add_parser("errata", help="the paper's misprints with corrections and witnesses")
    er.add_argument("--format", default="text", help="text, json or markdown")
    er.add_argument("--label", default=None, help="only this equation label (e.g. a1b1)")
    er.set_defaults(func=_cmd_errata)
    em = sub.add_parser("emit", help="regenerate src/higsym/_generated and derivations/latex (source checkout)")
    em.add_argument("--check", action="store_true", help="exit 1 with a diff if a checked-in file differs")
    em.set_defaults(func=lambda ns: __import__("higsym.symbolic.emit", fromlist=["main"]).main(
        ["--check"] if ns.check else []))
    ve = sub.add_parser("verify", help="re-run the verification gate of the generated code and print the table")
    ve.add_argument("--quick", action="store_true", help="quadrature routes only (no simulator)")
    ve.set_defaults(func=_cmd_verify)
    r = sub.add_parser("reproduce", help="regenerate the paper's results into a folder")
    r.add_argument("--out", default="out", help="output folder (default ./out)")
    r.add_argument("--skip-notebooks", action="store_true", help="do not execute the notebooks")
    r.add_argument("--skip-verification", action="store_true", help="do not re-run the verification gate")
    r.add_argument("--pd-poles", default="ideal,10,100",
                   help="PID table: PD poles as multiples of omega_t, 'ideal' for the ideal PD (default ideal,10,100)")
    r.add_argument("--closed-loop-frequencies", type=int, default=40, metavar="N",
                   help="closed-loop HOSIDFs of the PID loop at N frequencies per alpha (default 40, at least 2)")
    r.add_argument("--resume", action="store_true",
                   help="finish an interrupted run in the same folder (same options) instead of replacing it")
    r.add_argument("--no-cache", action="store_true",
                   help="compute everything afresh (default: reuse results cached for this exact source)")
    r.add_argument("--force", action="store_true", help="start even when the work estimate exceeds the budget")
    r.set_defaults(func=_cmd_reproduce)
    return p


def _cmd_reproduce(ns) -> int:
    from .paper.reproduce import check_request, parse_pd_poles
    from .paper.reproduce import main as reproduce

    pd_poles = parse_pd_poles(ns.pd_poles)
    check_request(pd_poles, ns.closed_loop_frequencies, ns.force, flags=True)  # reproduce's own, in the options' words
    return reproduce(ns.out, notebooks=not ns.skip_notebooks, verification=not ns.skip_verification,
                     pd_poles=pd_poles, closed_loop_frequencies=ns.closed_loop_frequencies,
                     force=ns.force, resume=ns.resume, cache=not ns.no_cache)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread while :func:`main` runs a command, as Ctrl-C raises KeyboardInterrupt.

    So that ``kill``, a job scheduler's or an IDE's stop ends a command as Ctrl-C does: its clean-up runs
    (no partial file; ``reproduce`` stops its workers and leaves a manifest that ``--resume`` finishes).

    Examples
    --------
    >>> issubclass(Terminated, KeyboardInterrupt), Terminated.status
    (True, 143)
    """

    status = 128 + 15  # the shell's status for a process ended by SIGTERM


def _raise_terminated(signum, _frame):
    raise Terminated()


class _TermAsInterrupt:
    """SIGTERM raises :class:`Terminated` in the block (main thread, where SIGTERM had its default action).

    With ``program`` (the ``higsym`` program itself, not a call from Python), an interrupt leaving the
    block leaves SIGINT and SIGTERM ignored for the moments left before the process exits: its clean-up
    is done (``reproduce`` has stopped its workers), and another signal would otherwise end it by the
    signal itself (SIGTERM's default action, or Python's finalization's, which puts the handlers back
    to the default) instead of with the one line and the status.
    """

    def __init__(self, program: bool):
        self.program = program

    def __enter__(self):
        self.old = None
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:  # an embedding program's own handler stays
            self.old = signal.signal(signal.SIGTERM, _raise_terminated)
        return self

    def __exit__(self, kind, *_) -> None:
        if self.old is None:
            return
        if self.program and kind is not None and issubclass(kind, KeyboardInterrupt):
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, signal.SIG_IGN)
        else:
            signal.signal(signal.SIGTERM, self.old)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``higsym`` command with the arguments ``argv`` (default ``sys.argv[1:]``).

    Returns the exit status: 0, or 2 after one line on stderr for bad input or an OS error
    (no traceback, nothing written); after one line, 130 when interrupted (Ctrl-C, SIGINT) and 143
    when terminated (SIGTERM, see :class:`Terminated`). An interrupted ``reproduce`` has stopped its
    worker processes and the kernels they started, and its ``manifest.json`` lets ``--resume``
    finish the run.

    Examples
    --------
    >>> main(["gamma", "--alpha", "1", "--omega-h", "1", "--k-h", "1", "--omega", "1", "--dps", "30"])
    1.57079632679489661923132169164
    0
    >>> main(["gamma", "--alpha", "2", "--omega-h", "1", "--k-h", "1", "--omega", "1"])   # alpha in [0, 1]
    2
    """
    try:
        with _TermAsInterrupt(program=argv is None):
            ns = build_parser().parse_args(argv)
            return ns.func(ns)
    except OSError as exc:
        where, reason = exc.filename, exc.strerror or str(exc)
        print(f"higsym: error: cannot write {where}: {reason}" if where else f"higsym: error: {reason}",
              file=sys.stderr)
        return 2
    except (_UsageError, ValueError, TypeError) as exc:
        print(f"higsym: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: one line, the shell's status (reproduce: --resume finishes)
        terminated = isinstance(exc, Terminated)
        print("higsym: terminated" if terminated else "higsym: interrupted", file=sys.stderr)
        return Terminated.status if terminated else 130


__all__ = ["ELEMENTS", "Terminated", "main", "build_parser"]


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
