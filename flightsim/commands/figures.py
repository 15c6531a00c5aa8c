"""``flightsim figures``: reproduce the papers' figures as PNG + CSV, with a report of every claim."""

from __future__ import annotations

import time
from pathlib import Path

from flightsim.errors import UserError

NAME = "figures"
HELP = "reproduce the papers' figures: one PNG and one CSV per figure, and report.md"


def add_arguments(p) -> None:
    p.add_argument("--out", type=Path, help="output directory (created if missing)")
    p.add_argument("--only", action="append", default=[], metavar="NAME", help="only this figure (repeatable)")
    p.add_argument("--list", action="store_true", help="list the figures and exit")
    p.add_argument("--trials", type=int, default=None, help="Monte Carlo trials (default: each figure's own)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")


def run(args) -> int:
    from flightsim.figures import registry, report_section, run_figure, save_figure

    figures = registry()
    if args.list:
        for spec in figures.values():
            print(f"{spec.name:28s} {spec.title}  [{spec.source}]")
        return 0
    if args.out is None:
        raise UserError("--out: an output directory is required (or give --list)")
    if args.trials is not None and args.trials < 1:
        raise UserError(f"--trials: must be at least 1, got {args.trials}")
    unknown = [n for n in args.only if n not in figures]
    if unknown:
        raise UserError(f"--only: unknown figure {unknown[0]!r}; see 'flightsim figures --list'")
    chosen = [figures[n] for n in args.only] if args.only else list(figures.values())

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    report = out / "report.md"
    header = [
        "# Figures reproduced by flightsim",
        "",
        f"Seed {args.seed}; trials: {'each figure its own' if args.trials is None else args.trials}.",
        "Each figure beside the paper's claim and the number this run measured.",
        "",
    ]
    sections: list[str] = []
    failures = 0
    try:
        from tqdm import tqdm

        progress = tqdm(chosen, desc="figures", unit="fig")
    except ImportError:  # pragma: no cover
        progress = chosen
    for spec in progress:
        t0 = time.perf_counter()
        try:
            result = run_figure(spec, seed=args.seed, trials=args.trials)
            save_figure(result, spec, out)
            sections.append(report_section(spec, result, None, time.perf_counter() - t0))
        except Exception as err:  # one figure's failure must not lose the others
            failures += 1
            sections.append(report_section(spec, None, f"{type(err).__name__}: {err}", time.perf_counter() - t0))
        report.write_text("\n".join(header + sections))
    n_fail_claims = sum(1 for s in sections if "| FAIL |" in s)
    print(f"wrote {len(chosen) - failures} figures to {out} ({failures} failed, {n_fail_claims} with failing claims)")
    return 1 if failures else 0
