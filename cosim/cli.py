"""The ``tribosim`` command line.

Exit codes: 0 success; 1 a check found problems or a run failed; 2 bad usage.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _fmu_build(args) -> int:
    from cosim.fmu_build import build_fmu, shipped_laws

    for law in args.laws or shipped_laws():
        print(build_fmu(law, force=args.force))
    return 0


def _fmu_check(args) -> int:
    from cosim.fmu_check import check_fmu

    return 0 if check_fmu(args.path, sizes=args.n) else 1


def _fmu_demo(args) -> int:
    from cosim.fmu_demo import run_demo

    summary = run_demo(Path(args.out))
    width = max(map(len, summary))
    for key, row in summary.items():
        print(f"{key:<{width}}  h(6 s) = {row['final_recession_m'] * 1e6:9.4f} um"
              f"  ({row['wall_time_s'] * 1e3:.0f} ms)")
    out = Path(args.out)
    print(f"figure: {out / 'fmu_demo.png'}\ntable:  {out / 'fmu_demo.csv'}\n"
          f"summary: {out / 'fmu_demo.json'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tribosim",
        description="Wear of both bodies of a sliding contact pair, by FMI co-simulation.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    fmu = sub.add_parser("fmu", help="build, check and demonstrate wear-law FMUs")
    fsub = fmu.add_subparsers(dest="fmu_command", required=True)

    b = fsub.add_parser("build", help="compile the shipped wear-law FMUs into build/fmus")
    b.add_argument("laws", nargs="*", help="laws to build (default: all shipped laws)")
    b.add_argument("--force", action="store_true", help="rebuild even if up to date")
    b.set_defaults(func=_fmu_build)

    c = fsub.add_parser("check", help="print an FMU's interface, validate it, and run it")
    c.add_argument("path", help="an .fmu file, or the name of a shipped law")
    c.add_argument("--n", type=int, nargs="+", default=None, metavar="N",
                   help="interface sizes to run (default: 1 7 5000 for array FMUs, 1 otherwise)")
    c.set_defaults(func=_fmu_check)

    d = fsub.add_parser("demo", help="run every shipped law on prescribed paper kinematics")
    d.add_argument("--out", default="results/demo", help="output folder (default: results/demo)")
    d.set_defaults(func=_fmu_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    from components.contract import ComponentError
    from cosim.fmu_build import FmuBuildError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ComponentError, FmuBuildError) as exc:
        print(f"tribosim: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
