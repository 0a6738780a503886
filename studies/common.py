"""What every study shares: its command line, its output folder, its runner settings, its table."""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

BACKENDS = ("loky", "dask", "sequential")


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def n_jobs_arg(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer (-1 = all cores), got {text!r}") from None
    if value == 0 or value < -1:
        raise argparse.ArgumentTypeError(f"expected -1 (all cores) or a positive integer, got {text!r}")
    return value


def study_parser(prog: str, description: str, budget: int) -> argparse.ArgumentParser:
    """The options every study takes (`--out`, `--seed`, `--n-jobs`, `--backend`, ...)."""
    parser = argparse.ArgumentParser(prog=prog, description=description,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--budget", type=positive_int, default=budget,
                        help="trials per learning run")
    parser.add_argument("--seed", type=non_negative_int, default=0,
                        help="seed of the run: the same seed gives the same trials for any --n-jobs")
    parser.add_argument("--n-jobs", type=n_jobs_arg, default=-1,
                        help="parallel trials (-1 = all cores)")
    parser.add_argument("--backend", choices=BACKENDS, default="loky",
                        help="where trials run: loky worker processes on this machine, or a Dask "
                             "cluster (with --scheduler), or sequential in this process")
    parser.add_argument("--scheduler", default=None,
                        help="Dask scheduler address, e.g. tcp://host:8786 (with --backend dask; "
                             "without it a local cluster is started)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: a new timestamped folder under runs/)")
    parser.add_argument("--resume", type=Path, default=None, metavar="DIR",
                        help="continue the study in folder DIR after its last complete batch, "
                             "with the settings stored there (only --n-jobs, --backend and "
                             "--scheduler may differ from the original run)")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run of a few short trials (for CI)")
    parser.add_argument("--no-progress", action="store_true", help="no live progress line")
    return parser


def check_backend_args(parser: argparse.ArgumentParser, args) -> None:
    if args.scheduler is not None and args.backend != "dask":
        parser.error(f"--scheduler {args.scheduler!r} needs --backend dask "
                     f"(got --backend {args.backend})")


def output_dir(args, study: str) -> Path:
    """The folder a study writes to: --resume DIR, --out, or runs/<timestamp>-<study>."""
    if args.resume is not None:
        if not args.resume.is_dir():
            raise SystemExit(f"--resume {args.resume}: no such study folder")
        return args.resume
    if args.out is not None:
        return args.out
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{stamp}-{study}"


def open_study(args, study: str, settings: dict) -> tuple[Path, dict, bool]:
    """(output folder, the study's settings, resuming?) for a study's ``main``.

    A resume takes the settings stored in the folder's ``study.json``; a new study refuses a
    folder that already holds one (a study folder is never overwritten) and stores its own.
    """
    out = output_dir(args, study)
    path = out / "study.json"
    if args.resume is not None:
        if not path.exists():
            raise SystemExit(f"--resume {out}: no study.json, not a {study} study folder")
        stored = json.loads(path.read_text())
        if stored.get("study") != study:
            raise SystemExit(f"--resume {out}: holds a {stored.get('study')!r} study, not {study}")
        return out, stored, True
    if path.exists():
        raise SystemExit(f"{out} already holds a study; use --resume {out} to continue it or "
                         f"choose another --out (a study folder is never overwritten)")
    out.mkdir(parents=True, exist_ok=True)
    write_json(path, settings)
    return out, settings, False


def begin_study(parser: argparse.ArgumentParser, argv, study: str, settings) -> tuple:
    """The opening every study's ``main`` shares: parse ``argv``, check the backend options,
    open (or resume) the study folder with ``settings(args)``, start the clock.

    Returns (args, output folder, settings, resuming?, Stopwatch).
    """
    args = parser.parse_args(argv)
    check_backend_args(parser, args)
    out, cfg, resume = open_study(args, study, settings(args))
    return args, out, cfg, resume, Stopwatch()


def effective_jobs(n_jobs: int) -> int:
    return (os.cpu_count() or 1) if n_jobs == -1 else n_jobs


def write_json(path: Path, data) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_json_default) + "\n")
    os.replace(tmp, path)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON-serialisable: {value!r}")


def format_table(headers: Sequence[str], rows: Iterable[Sequence]) -> str:
    cells = [[_cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h)
              for i, h in enumerate(headers)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in cells]
    return "\n".join([line, sep, *body])


def _cell(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


class Stopwatch:
    def __init__(self):
        self.start = time.perf_counter()

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.start


def say(text: str = "") -> None:
    print(text, flush=True)


def warn(text: str) -> None:
    print(text, file=sys.stderr, flush=True)
