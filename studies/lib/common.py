"""What every study shares: its command line, its output folder, its runner settings, its table."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from hybrid.errors import UsageError, add_debug_option, cli_main
from hybrid.runner import LOCK, FolderLock, max_n_jobs
from hybrid.runner.store import (
    is_leftover_temporary,
    remove_leftover_temporaries,
    write_text_atomic,
)

BACKENDS = ("loky", "dask", "sequential")
# the packages whose versions decide a study's trials (a robot trial is chaotic: a last-digit
# change in pycma's sampling, pybullet's contacts or numpy's linear algebra changes every later
# trial; measured: cma 4.6.0 and 4.5.0 give other flagship trials from the same seed)
RECORDED_PACKAGES = ("hybrid-qarl", "numpy", "scipy", "cma", "pybullet", "joblib", "matplotlib")
STUDY_FILE = "study.json"
# options a resume may give: how the trials run, not which trials
EXECUTION_OPTIONS = ("n_jobs", "backend", "scheduler", "no_progress")
EXPLICIT = "explicit_options"  # the args attribute: the options the command line gives
RESUMED_UNDER = "resumed_under"  # study.json: the environments of resumes under other versions
_NOT_SETTINGS = EXECUTION_OPTIONS + ("resume", "out", "debug", EXPLICIT)


def _int_argument(low: int, expected: str):
    """An argparse type: an int >= ``low``, else "expected <expected>, got '<text>'"."""

    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    return convert


positive_int = _int_argument(1, "a positive integer")
non_negative_int = _int_argument(0, "an integer >= 0")


SEEDS_HELP = (
    "the seeds to run at, a range A-B or a list A,B,C (one seed: --seed N); every learning run "
    "runs at each, the first seed's runs draw the figures, and summary.json and the table give "
    "the median and the range over the seeds"
)


MAX_SEEDS = 1000  # a study's seed list; a longer range is a typo, not a study


def seed_list(text: str) -> list[int]:
    """Seeds as ``A-B`` (inclusive range) or ``A,B,C``: distinct integers >= 0, in order.

    A bare integer is refused: it reads as a count of seeds as well as a seed (one seed is
    ``--seed N``)."""
    if text.strip().isdigit():
        raise argparse.ArgumentTypeError(
            f"expected a range A-B or a list A,B,C, got {text!r} (one seed: --seed {text.strip()})"
        )
    try:
        if "-" in text:
            low, high = (int(part) for part in text.split("-"))
            if high - low >= MAX_SEEDS:
                raise argparse.ArgumentTypeError(
                    f"expected at most {MAX_SEEDS} seeds, got {text!r} ({high - low + 1} seeds)"
                )
            seeds = list(range(low, high + 1))
        else:
            seeds = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seeds as A-B or A,B,C, got {text!r}") from None
    if len(seeds) > MAX_SEEDS:
        raise argparse.ArgumentTypeError(
            f"expected at most {MAX_SEEDS} seeds, got {len(seeds)} in {text[:40]!r}"
        )
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(
            f"expected distinct seeds >= 0 as A-B or A,B,C, got {text!r}"
        )
    return seeds


def add_seeds_option(parser: argparse.ArgumentParser, default: str | None) -> None:
    """``--seeds A-B|A,B,C``, the one spelling of a study's seed list (``seed_list``).

    ``default`` is the study's seeds without the option (None: ``--seed`` alone); ``--seed S``
    given without ``--seeds`` is the one seed S (``parse_study_args``)."""
    parser.add_argument(
        "--seeds", type=seed_list, default=default, metavar="A-B|A,B,C", help=SEEDS_HELP
    )


def add_batch_size_option(parser: argparse.ArgumentParser, default: int, text: str) -> None:
    """``--batch-size``: the trials a study asks for and runs together."""
    parser.add_argument("--batch-size", type=positive_int, default=default, help=text)


def add_duration_option(parser: argparse.ArgumentParser) -> None:
    """``--duration``: a learning trial's length (checked by a dry build of the study's trial)."""
    parser.add_argument(
        "--duration", type=finite_float, default=20.0, help="trial length in s, in (0, 3600]"
    )


def add_options(parser: argparse.ArgumentParser, rows, default=None) -> None:
    """One option per (flag, type, help) or (flag, type, default, help) row, in the rows'
    order; a three-field row takes ``default``."""
    for row in rows:
        flag, kind, *value, text = row
        parser.add_argument(flag, type=kind, default=value[0] if value else default, help=text)


def _one_seed(parser: argparse.ArgumentParser, args, given: dict) -> None:
    """``--seed S`` without ``--seeds`` runs the one seed S; with ``--seeds`` it must be their
    first (the study's main seed)."""
    if "seeds" not in vars(args) or "seed" not in given:
        return
    if "seeds" not in given:
        args.seeds = [args.seed]
    elif args.seeds[0] != args.seed:
        parser.error(
            f"--seed {args.seed} with --seeds {','.join(map(str, args.seeds))}: the first of "
            "--seeds is the study's seed; give --seeds alone"
        )


def finite_float(text: str) -> float:
    """A finite number (its range is checked by a dry build of the study's trial)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def n_jobs_arg(text: str) -> int:
    """``--n-jobs``: -1 (all cores) or 1 .. ``hybrid.runner.max_n_jobs()``."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected an integer (-1 = all cores), got {text!r}"
        ) from None
    if value == 0 or value < -1:
        raise argparse.ArgumentTypeError(
            f"expected -1 (all cores) or a positive integer, got {text!r}"
        )
    if value > max_n_jobs():
        raise argparse.ArgumentTypeError(
            f"expected at most {max_n_jobs()} (4 x this machine's cores; -1 = all cores), "
            f"got {text!r}"
        )
    return value


def _flag(dest: str) -> str:
    """The command-line spelling of an option's dest (``switch_when`` -> ``--switch-when``)."""
    return "--" + dest.replace("_", "-")


def _resumable_text(resume_may_change: Sequence[str]) -> str:
    """The options a resume may give: how trials run, then the study's own."""
    names = [_flag(d) for d in (*EXECUTION_OPTIONS, *resume_may_change)]
    return ", ".join(names[:-1]) + " and " + names[-1]


def censored_median(values: Sequence[float | None]) -> float | None:
    """Median of first successes with None = none within the budget (+inf); None if the median
    itself is censored (half the values or more are None: it would lie between a found value
    and one nobody measured)."""
    med = float(np.median([math.inf if v is None else v for v in values]))
    return med if math.isfinite(med) else None


def study_parser(
    prog: str, description: str, budget: int, resume_may_change: Sequence[str] = ()
) -> argparse.ArgumentParser:
    """The options every study takes (`--out`, `--seed`, `--n-jobs`, `--backend`, ...);
    ``resume_may_change``: the study's options a ``--resume`` may give anew (its help says so)."""
    parser = argparse.ArgumentParser(
        prog=prog, description=description, formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    parser.add_argument(
        "--budget", type=positive_int, default=budget, help="trials per learning run"
    )
    parser.add_argument(
        "--seed",
        type=non_negative_int,
        default=0,
        help="seed of the run: the same seed gives the same trials for any --n-jobs",
    )
    parser.add_argument(
        "--n-jobs", type=n_jobs_arg, default=-1, help="parallel trials (-1 = all cores)"
    )
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="loky",
        help="where trials run: loky worker processes on this machine, or a Dask "
        "cluster (with --scheduler), or sequential in this process",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        help="Dask scheduler address, e.g. tcp://host:8786 (with --backend dask; "
        "without it a local cluster is started)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: a new timestamped folder under runs/)",
    )
    parser.add_argument(
        "--resume",
        type=Path,
        default=None,
        metavar="DIR",
        help="continue the study in folder DIR after its last complete batch, with the "
        f"settings stored there (only {_resumable_text(resume_may_change)} may differ from the "
        "original run"
        + (
            ", and those of the study's own that are not given keep their stored values"
            if resume_may_change
            else ""
        )
        + "; other options are refused unless they equal the stored ones)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a smoke run of a few short trials (for CI); an option given with it keeps the "
        "value given (--quick --budget 20 runs 20 trials)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no live progress line")
    add_debug_option(parser)
    return parser


def check_backend_args(parser: argparse.ArgumentParser, args) -> None:
    if args.scheduler is not None and args.backend != "dask":
        parser.error(
            f"--scheduler {args.scheduler!r} needs --backend dask (got --backend {args.backend})"
        )
    if args.resume is not None and args.out is not None:
        parser.error(
            f"--out {args.out} with --resume {args.resume}: a resume writes to the "
            "folder it continues; drop --out"
        )


def output_dir(args, study: str) -> Path:
    """The folder a study writes to: --resume DIR, --out, or runs/<timestamp>-<study>."""
    if args.resume is not None:
        if not args.resume.is_dir():
            raise UsageError(f"--resume {args.resume}: no such study folder")
        return args.resume
    if args.out is not None:
        return args.out
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{stamp}-{study}"


def given_options(parser: argparse.ArgumentParser, argv) -> dict[str, str]:
    """{dest: option string} of the options ``argv`` gives explicitly."""
    saved = [(action, action.default) for action in parser._actions]
    try:
        for action, _ in saved:
            action.default = argparse.SUPPRESS
        given = vars(parser.parse_args(argv))
    finally:
        for action, default in saved:
            action.default = default
    names = {a.dest: a.option_strings[0] for a in parser._actions if a.option_strings}
    return {dest: names.get(dest, dest) for dest in given}


def _arguments(args) -> dict:
    """The command line's settings options as JSON data (what a resume compares against)."""
    return json.loads(
        json.dumps(
            {k: v for k, v in vars(args).items() if k not in _NOT_SETTINGS}, default=_json_default
        )
    )


def _foreign_files(out: Path) -> list[str]:
    """What in ``out`` is not the lock or a leftover temporary file of an interrupted write (a
    study killed while it wrote its first ``study.json`` leaves only that behind)."""
    if not out.is_dir():
        return []
    return sorted(
        p.name for p in out.iterdir() if p.name != LOCK and not is_leftover_temporary(p.name)
    )


def _check_new_folder(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file, not a folder; choose another --out")
    if (out / STUDY_FILE).exists():
        raise UsageError(
            f"{out} already holds a study; use --resume {out} to continue it or "
            "choose another --out (a study folder is never overwritten)"
        )
    foreign = _foreign_files(out)
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise UsageError(
            f"--out {out} is not empty ({shown}) and holds no study; a study "
            "writes only into a new or empty folder: choose another --out"
        )


_study_locks: list[FolderLock] = []


def _lock(out: Path) -> None:
    _study_locks.append(FolderLock(out).acquire())


def release_study_locks() -> None:
    while _study_locks:
        _study_locks.pop().release()


def _require_study(out: Path, study: str) -> Path:
    path = out / STUDY_FILE
    if not path.exists():
        raise UsageError(f"--resume {out}: no {STUDY_FILE}, not a {study} study folder")
    return path


def _read_study(out: Path, study: str) -> dict:
    path = _require_study(out, study)
    try:
        stored = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
        raise UsageError(
            f"{path} is not valid JSON ({exc}); the study's settings are lost: "
            "restore the file or start the study again in a new folder"
        ) from None
    if not isinstance(stored, dict):
        raise UsageError(
            f"{path} is not a study's settings (a JSON object); restore it or "
            "start the study again in a new folder"
        )
    if stored.get("study") != study:
        raise UsageError(f"--resume {out}: holds a {stored.get('study')!r} study, not {study}")
    return stored


def _check_resume_options(
    out: Path, stored_args: dict | None, args, given: dict, may_change: Sequence[str]
) -> None:
    conflicts = []
    current = _arguments(args)
    if stored_args is not None and not isinstance(stored_args, dict):
        raise UsageError(
            f"{out / STUDY_FILE}: arguments={stored_args!r:.60} is not a dict of the options the "
            "study was started with; restore the file or start the study in a new folder"
        )
    for dest, option in given.items():
        if dest in _NOT_SETTINGS or dest in may_change:
            continue
        if stored_args is None:
            conflicts.append(f"{option} (this folder does not store its options)")
        elif dest not in stored_args:
            conflicts.append(f"{option} (this folder was written before {option} existed)")
        elif stored_args[dest] != current.get(dest):
            conflicts.append(f"{option} {current.get(dest)} (the study has {stored_args[dest]})")
    if conflicts:
        raise UsageError(
            f"--resume {out} continues with its stored settings; refusing "
            f"{'; '.join(conflicts)}. Only {_resumable_text(may_change)} may be given"
        )


def _keep_stored_options(
    out: Path, args, stored_args, given: dict, may_change: Sequence[str]
) -> None:
    """A resume's options that it may change but does not give keep the values stored in the
    folder (not the command line's defaults): a study interrupted with ``--switch-when no-go``
    goes on with it. A stored value of another kind than the option's is refused in one line."""
    if not isinstance(stored_args, dict):
        return
    for dest in may_change:
        if dest in given or dest not in stored_args:
            continue
        value, default = stored_args[dest], getattr(args, dest, None)
        if not _same_kind(value, default):
            flag = _flag(dest)
            raise UsageError(
                f"{out / STUDY_FILE}: arguments {dest}={value!r:.60} is not a value of {flag}; "
                f"restore the file or give {flag} on the command line"
            )
        setattr(args, dest, value)


def _same_kind(value, default) -> bool:
    """``value`` can stand where ``default`` stood: None either way, or numbers both (not
    bools), or the same type."""
    if value is None or default is None:
        return True
    numbers = (int, float)
    if isinstance(default, numbers) and not isinstance(default, bool):
        return isinstance(value, numbers) and not isinstance(value, bool)
    return type(value) is type(default)


def open_study(
    args,
    study: str,
    settings: Callable[[object], dict],
    *,
    given: dict,
    check: Callable[[dict], None] | None = None,
    resume_may_change: Sequence[str] = (),
) -> tuple[Path, dict, bool]:
    """(output folder, the study's settings, resuming?) for a study's ``main``.

    A resume takes the settings stored in the folder's ``study.json`` and refuses options that
    differ from them (other than how the trials run and ``resume_may_change``); a new study
    refuses a folder that holds anything (a study folder is never overwritten, a user's folder
    never written into) and validates its settings (``settings(args)``, then ``check(cfg)``, a
    dry build of its trial and optimizer) before it writes anything. The folder's lock is held
    until the study ends (``run_study``).
    """
    out = output_dir(args, study)
    if args.resume is not None:
        _require_study(out, study)  # before a .lock is written into the folder
        _lock(out)
        remove_leftover_temporaries(out)
        stored = _read_study(out, study)
        stored_args = stored.pop("arguments", None)
        started, resumed = stored.pop("environment", None), stored.pop(RESUMED_UNDER, None)
        other = _check_environment(out, started)
        _check_resume_options(out, stored_args, args, given, resume_may_change)
        _keep_stored_options(out, args, stored_args, given, resume_may_change)
        _validated(check, stored, out / STUDY_FILE)
        if other is not None:
            _record_environment(out, resumed, other)
        return out, stored, True
    cfg = settings(args)
    _validated(check, cfg, None)
    _check_new_folder(out)
    out.mkdir(parents=True, exist_ok=True)
    _lock(out)
    _check_new_folder(out)  # again under the lock: another study may have started here
    remove_leftover_temporaries(out)
    write_json(
        out / STUDY_FILE, {**cfg, "arguments": _arguments(args), "environment": environment()}
    )
    return out, cfg, False


def store_resume_settings(out: Path, settings: dict, args, options: Sequence[str]) -> None:
    """Record in ``out/study.json`` what a ``--resume`` gave anew (``resume_may_change``): the
    ``settings`` it changed and its ``options`` in ``arguments``, so the folder says what was
    run; everything else in the file is kept."""
    path = out / STUDY_FILE
    stored = json.loads(path.read_text())  # read and checked by open_study, under the lock
    arguments = stored.get("arguments")
    if isinstance(arguments, dict):
        current = _arguments(args)
        arguments.update({k: current.get(k) for k in options})
    write_json(path, {**stored, **settings})


def _validated(check, cfg: dict, path: Path | None) -> None:
    if check is None:
        return
    try:
        check(cfg)
    except (ValueError, TypeError, KeyError) as exc:
        where = f"{path}: " if path is not None else ""
        text = str(exc) if not isinstance(exc, KeyError) else f"field {exc} is missing"
        raise UsageError(f"{where}bad settings: {text}") from None


def parse_study_args(parser: argparse.ArgumentParser, argv) -> tuple:
    """(args, the options ``argv`` gives) of a study's command line, its backend and seed
    options checked (``--seed S`` alone is the one seed S of a study that takes ``--seeds``)."""
    args = parser.parse_args(argv)
    check_backend_args(parser, args)
    given = given_options(parser, argv)
    _one_seed(parser, args, given)
    setattr(args, EXPLICIT, frozenset(given))
    return args, given


def quick_values(args, quick: bool, **presets) -> dict:
    """{option: value} of ``presets``' options: with ``quick`` (``--quick``) each takes its
    preset, unless the command line gives the option (an explicit value wins over the preset);
    a number preset caps the value, a callable maps it, anything else replaces it. Each value is
    also set on ``args``, so the options a study folder stores are the ones that ran (a resume
    of a ``--quick`` study compares ``--budget 6`` against its 6 trials, not the default 500)."""
    values = {}
    for dest, preset in presets.items():
        value = getattr(args, dest)
        if quick and dest not in getattr(args, EXPLICIT, ()):
            if callable(preset):
                value = preset(value)
            elif isinstance(preset, (int, float)):
                value = min(value, preset)
            else:
                value = preset
        values[dest] = value
        setattr(args, dest, value)
    return values


def begin_study(
    parser: argparse.ArgumentParser,
    argv,
    study: str,
    settings,
    *,
    check: Callable[[dict], None] | None = None,
    resume_may_change: Sequence[str] = (),
) -> tuple:
    """The opening every study's ``main`` shares: parse ``argv`` (``parse_study_args``), open
    (or resume) the study folder with ``settings(args)``, start the clock.

    Returns (args, output folder, settings, resuming?, Stopwatch).
    """
    args, given = parse_study_args(parser, argv)
    out, cfg, resume = open_study(
        args, study, settings, given=given, check=check, resume_may_change=resume_may_change
    )
    return args, out, cfg, resume, Stopwatch()


def command_line(prog: str, argv=None) -> str:
    """The command a study was run with (its arguments: ``argv``, else the process's)."""
    return " ".join([prog, *(sys.argv[1:] if argv is None else argv)])


def run_study(main: Callable[[list[str] | None], int], argv, prog: str) -> int:
    """A study's ``main``: expected errors as one line and exit code 2 (``hybrid.errors``), the
    study folder's lock released at the end."""
    try:
        return cli_main(main, argv, prog, stop_hint=_resume_hint)
    finally:
        release_study_locks()


def _resume_hint() -> str:
    """How to continue a stopped study: the folder it holds (none before it opened one)."""
    return f"; continue it with --resume {_study_locks[0].folder}" if _study_locks else ""


def environment() -> dict:
    """The Python and the package versions a study ran with (``RECORDED_PACKAGES``; None for
    one that is not installed), written into study.json and summary.json: the same seed gives
    the same trials with the same versions."""
    import platform
    from importlib import metadata

    def version(name):
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return None

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "packages": {name: version(name) for name in RECORDED_PACKAGES},
    }


def _check_environment(out: Path, stored: dict | None) -> dict | None:
    """Say which package versions differ from those the study started with (its later trials
    may then differ from an uninterrupted run's) and return this session's environment if any
    does; a folder written before versions were recorded says nothing."""
    if not isinstance(stored, dict) or not isinstance(stored.get("packages"), dict):
        return None
    current = environment()
    now = current["packages"]
    changed = [
        f"{name} {stored['packages'][name]} -> {now[name]}"
        for name in now
        if name in stored["packages"] and stored["packages"][name] != now[name]
    ]
    if changed:
        say(
            f"resuming {out} with other package versions than it started with ("
            + ", ".join(changed)
            + "): the trials from here on may differ from an uninterrupted run's"
        )
        return current
    return None


def _record_environment(out: Path, resumed, current: dict) -> None:
    """Add ``current`` to study.json's ``resumed_under`` (the environments of the resumes under
    other versions than the study started with), unless it is there already."""
    earlier = resumed if isinstance(resumed, list) else []
    if current not in earlier:
        path = out / STUDY_FILE
        write_json(path, {**json.loads(path.read_text()), RESUMED_UNDER: [*earlier, current]})


def summary_environment(out: Path) -> dict:
    """summary.json's ``environment``: this session's; for a study resumed under other versions
    also ``sessions``, study.json's first environment and then each one a resume ran under (its
    trials came from all of them)."""
    current = environment()
    try:
        stored = json.loads((out / STUDY_FILE).read_text())
    except (OSError, ValueError):
        return current
    resumed = stored.get(RESUMED_UNDER) if isinstance(stored, dict) else None
    if isinstance(resumed, list) and resumed:
        current["sessions"] = [stored.get("environment"), *resumed]
    return current


def write_json(path: Path, data) -> None:
    """Write ``data`` as indented JSON, atomically (an error names ``path``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps(data, indent=2, default=_json_default) + "\n")


def read_cache(path: Path) -> dict | None:
    """A study's cache file (results it computes again from the folder's runs when they are
    missing): its JSON object; None if it is absent, or damaged (not JSON, not an object: said in
    one line naming it, and computed again)."""
    if not path.exists():
        return None
    try:
        stored = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
        warn(f"{path} is not valid JSON ({exc}); computing it again")
        return None
    if not isinstance(stored, dict):
        warn(f"{path} holds {stored!r:.40}, expected a JSON object; computing it again")
        return None
    return stored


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
    widths = [
        max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)
    ]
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
