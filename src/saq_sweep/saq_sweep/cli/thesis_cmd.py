"""``saq demo``, ``saq figures``, ``saq damper-fit`` and ``saq compare``: the thesis reproduced
(the main job, every analytical figure with the findings, the Appendix 1 damper fits) and
every law on one car."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from saq_sweep.cli.common import (CliError, add_bag_compression_option, add_car_options, check_out, count, omega_spec,
                                  positive, resolve_params, versions)
from saq_controller.laws import default_gains, gains_text
from saq_plant.model.params import DEFAULT_PRESET

__all__ = ["register_demo", "run_demo", "register_figures", "run_figures", "register_damper_fit", "run_damper_fit", "register_compare", "run_compare"]


# ----------------------------------------------------------------------------- saq demo


def register_demo(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("demo", help="the main job: passive vs types 1, 2*, 3 at the Fig. 3.25 settings")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder (default out/demo)")
    p.add_argument("--engine", choices=("ideal", "graph"), default="graph",
                   help="graph (default): plant/controller/sweep nodes, bags recorded; ideal: core engine")
    p.add_argument("--omega", type=omega_spec, default=(1.0, 150.0, 12), metavar="START:STOP:N",
                   help="frequencies, rad/s, log-spaced (default 1:150:12)")
    add_bag_compression_option(p)
    p.set_defaults(func=run_demo)
    return p


def run_demo(args: argparse.Namespace) -> int:
    from saq_sweep.runs import demo

    check_out(args.out)
    return demo.run_demo(args.out, engine=args.engine, omega=args.omega, bag_compression=args.bag_compression)


# ----------------------------------------------------------------------------- saq figures


def register_figures(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "figures", help="reproduce the thesis figures (Chapters 3-4, A.7-A.9) and check its findings",
        description="Computes every figure of the registry in saq_sweep.thesis.figures in parallel, writes one PNG per "
                    "thesis figure (fig_3_2a.png ...), then report.md and report.html with the findings table.")
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    p.add_argument("--jobs", type=count("jobs", minimum=1), default=None, help="worker processes (default: os.cpu_count())")
    p.add_argument("--only", default=None, metavar="IDS",
                   help="comma-separated figure ids (e.g. 3.6,4.7); skips the findings")
    p.set_defaults(func=run_figures)
    return p


def run_figures(args: argparse.Namespace) -> int:
    import time

    from saq_sweep.thesis.figures import FIGURES
    from saq_sweep.thesis.reproduce import run_all

    check_out(args.out)
    ids = None
    if args.only:
        ids = [s.strip() for s in args.only.split(",") if s.strip()]
        bad = [i for i in ids if i not in FIGURES]
        if bad:
            raise CliError(f"--only: unknown figure id(s) {', '.join(bad)} (known: {', '.join(FIGURES)})")
    t0 = time.perf_counter()
    res = run_all(args.out, jobs=args.jobs, figure_ids=ids, with_findings=ids is None)
    dt = time.perf_counter() - t0
    print(f"saq figures: {len(res.figures)} figures, {len(res.findings)} findings, {res.n_tasks} computations "
          f"in {dt:.1f} s")
    if res.findings:
        counts: dict[str, int] = {}
        for f in res.findings:
            counts[f.verdict] = counts.get(f.verdict, 0) + 1
        print("saq figures: verdicts " + ", ".join(f"{k} {v}" for k, v in counts.items()))
        print(f"saq figures: report {res.report_md.resolve()}")
    else:
        print(f"saq figures: PNGs in {Path(args.out).resolve()}")
    return 0


# ----------------------------------------------------------------------------- saq damper-fit


def register_damper_fit(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("damper-fit", help="fit Tables A.1-A.3, compare with Table A.4, plot Figs. A.7-A.9")
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=run_damper_fit)
    return p


def run_damper_fit(args: argparse.Namespace) -> int:
    from saq_sweep.thesis import damper_fit
    from saq_plant.shared.atomic import write_atomic

    check_out(args.out)
    result = damper_fit.compare_with_table()
    report = damper_fit.format_fit_report(result)
    pngs = damper_fit.plot_damper_characteristics(result, args.out)
    write_atomic(args.out / "damper_fit.txt", report)
    print(report)
    print(f"saq damper-fit: wrote {args.out / 'damper_fit.txt'} and {', '.join(str(p) for p in pngs)}")
    return 0


# ----------------------------------------------------------------------------- saq compare


def register_compare(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:  # type: ignore[type-arg]
    on, off = (v for _, v in default_gains("type4"))  # the damper range of the two-state laws (Fig. 4.4)
    p = subparsers.add_parser(
        "compare", help=f"every law against passive {gains_text('passive').replace('=', ' = ')} and the active LQR "
                        "bound: curves, bands, claims",
        description="Sweeps every law of saq_sweep.analysis.compare.COMPARE_CASES with the ideal engine (the two-state "
                    f"laws on one damper range, ζ in [{off!r}, {on!r}]) and writes compare.csv, compare.md, "
                    "compare.png and run.yaml.")
    add_car_options(p, default_preset=DEFAULT_PRESET)
    p.add_argument("--omega", type=omega_spec, default=(1.0, 150.0, 150), metavar="START:STOP:N",
                   help="log-spaced frequencies in rad/s (default 1:150:150)")
    p.add_argument("--amplitude", type=positive("amplitude"), default=0.01, help="base amplitude A in m (default 0.01)")
    p.add_argument("--jobs", type=int, default=0, help="worker processes (0: one per CPU)")
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    p.set_defaults(func=run_compare)
    return p


def run_compare(args: argparse.Namespace) -> int:
    from saq_plant.shared.atomic import write_atomic
    from saq_plant.model.steady import log_omegas

    from saq_sweep.runs.forkmap import default_jobs, fork_imap
    from saq_sweep.runs.progress_bar import tracked
    from saq_sweep.analysis.compare import (band_rows, band_table_markdown, check_claims, claims_markdown, compare_laws,
                                   comparison_csv, plot_comparison)
    from saq_sweep.io.runyaml import dump_yaml

    check_out(args.out)
    if args.jobs < 0:
        raise CliError(f"--jobs: must be >= 0 (got {args.jobs})")
    params = resolve_params(args)
    if params.friction_N > 0:
        raise CliError("--friction: saq compare runs laws (ADD, SH-ADD, PDD) that refuse guide friction")
    start, stop, n = args.omega
    omegas = [float(w) for w in log_omegas(start, stop, n)]
    jobs = args.jobs or default_jobs()
    comp = compare_laws(params, omegas, args.amplitude,
                        map_fn=lambda f, xs: tracked(fork_imap(f, xs, jobs), len(xs), "saq compare"))
    rows = band_rows(comp)
    claims = check_claims(rows)
    text = ("# Every law on one car\n\n" + band_table_markdown(comp, rows)
            + "\n## The literature's claims\n\n" + claims_markdown(claims))
    record = {
        "command": "saq compare",
        "params": params.as_dict(),
        "amplitude_m": args.amplitude,
        "omega": {"start_rad_s": start, "stop_rad_s": stop, "n": n, "spacing": "log"},
        "natural_frequencies_rad_s": list(comp.natural_frequencies_rad_s),
        "cases": [{"key": c.key, "law": c.law, "gains": dict(c.gains), "role": c.role, "family": c.family}
                  for c in comp.cases],
        "bands": [{"law": r.key, **{b: v for b, v in r.values.items()}, "unconverged": r.unconverged} for r in rows],
        "claims": [{"claim": c.claim, "source": c.source, "holds": c.holds, "detail": c.detail} for c in claims],
        "not_converged": [{"law": c.key, "omega_rad_s": float(w), "status": s, "reason": why}
                          for c in comp.cases
                          for w, s, why in zip(comp.omega_rad_s, comp.status[c.key], comp.reasons[c.key])
                          if s != "converged"],
        "versions": versions(),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    plot_comparison(comp, args.out / "compare.png")
    write_atomic(args.out / "compare.csv", comparison_csv(comp))
    write_atomic(args.out / "compare.md", text)
    write_atomic(args.out / "run.yaml", dump_yaml(record))
    print(text, end="")
    print(f"saq compare: wrote {args.out}/compare.csv, compare.md, compare.png, run.yaml")
    return 0
