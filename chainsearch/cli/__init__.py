"""The chainsearch command: models, samplers, parameters, node maps, searches and experiments.

Run ``chainsearch COMMAND --help`` for one command's options.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from chainsearch._utils import optional_module
from chainsearch.cli.arguments import (_PARAMS_HELP, _TARGETS_HELP, _house, _jobs, _method, _methods, _non_negative_int, _option,
                                       _params, _parse_evidence, _positive_float, _positive_int, _start, _targets)
from chainsearch.exceptions import ChainsearchError, EvidenceError, FormatError, OptionError, OutputError

__all__ = ["main"]


def _backend_line(backend: str | None = None) -> str:
    from chainsearch.world.geometry import provenance

    prov = provenance(backend)
    return f"ray casting: {prov.pop('backend')} ({', '.join(f'{k} {v}' for k, v in prov.items())})"


def _coerce_evidence(g, evidence: dict[str, str]) -> dict:
    # States typed on a command line are strings; match them to the model's labels by their text.
    out = {}
    for name, text in evidence.items():
        if name in g:
            by_text = {str(s): s for s in g.states(name)}
            out[name] = by_text.get(text, text)
        else:
            out[name] = text
    return out


def format_marginals(g, marginals: dict[str, np.ndarray], *, digits: int = 4) -> str:
    """One line per variable: ``name  state=p  state=p ...``."""
    width = max((len(v) for v in marginals), default=0)
    lines = []
    for v, m in marginals.items():
        cells = "  ".join(f"{s}={p:.{digits}f}" for s, p in zip(g.states(v), m))
        lines.append(f"{v:<{width}}  {cells}")
    return "\n".join(lines)


def _cmd_marginals(args: argparse.Namespace) -> int:
    from chainsearch.inference.exact import exact_marginals
    from chainsearch.model.document import load_model

    g = load_model(args.model)
    evidence = _coerce_evidence(g, _parse_evidence(args.evidence))
    m = exact_marginals(g, evidence=evidence, variables=args.variables)
    print(f"model: {args.model}  ({g!r})")
    print(f"evidence: {evidence or 'none'}")
    print(format_marginals(g, m))
    return 0


def _cmd_compare_samplers(args: argparse.Namespace) -> int:
    import pandas as pd

    from chainsearch.inference.compare import compare_samplers
    from chainsearch.model.document import load_model

    from chainsearch._utils import check_output_path

    if args.plot:
        check_output_path(args.plot, what="figure")
    g = load_model(args.model)
    evidence = _coerce_evidence(g, _parse_evidence(args.evidence))
    if args.variable is not None and args.variable not in g.variables:
        raise EvidenceError(f"--variable {args.variable!r}: not a variable of {args.model}")
    if args.n_samples is None and args.budget is None:
        args.n_samples = 2000
    df = compare_samplers(
        g,
        args.samplers,
        evidence=evidence,
        n_samples=args.n_samples,
        budget_seconds=args.budget,
        n_chains=args.chains,
        seed=args.seed,
        progress=True,
    )
    print(f"model: {args.model}  ({g!r})")
    print(f"evidence: {evidence or 'none'}")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(df.to_string(float_format=lambda x: f"{x:.4g}"))
    if args.plot:
        from chainsearch.inference.plots import plot_sampler_comparison

        plot_sampler_comparison(df.attrs["results"], variable=args.variable, exact=df.attrs["exact"] or None,
                                states=df.attrs["states"], path=args.plot)
        print(f"wrote {args.plot}")
    return 0


def _cmd_fit(args: argparse.Namespace) -> int:
    from chainsearch._utils import check_output_path
    from chainsearch.learning.search_parameters import SearchParameters, fit_search_parameters

    check_output_path(args.output, what="parameter file")
    params = None
    from tqdm.auto import tqdm

    for path in tqdm(args.pairs, desc="counting", unit="file", disable=None, leave=False):
        part = fit_search_parameters(path, pseudocount=args.pseudocount)
        params = part if params is None else params.merge(part)
    assert params is not None
    print(f"fitted {len(args.pairs)} file(s): {', '.join(args.pairs)}")
    print(params.summary(k=5))
    params.save(args.output)
    # read back what was written, so a bad write cannot pass unnoticed
    SearchParameters.load(args.output)
    print(f"wrote {args.output}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from chainsearch.learning.search_parameters import SearchParameters

    params = SearchParameters.load(args.params)
    print(f"{args.params}:")
    print(params.summary(k=args.top))
    return 0


def _cmd_nodemap(args: argparse.Namespace) -> int:
    from collections import Counter

    from chainsearch._utils import check_output_path
    from chainsearch.maps import OccupancyGrid, build_node_map, plot_node_map

    from tqdm.auto import tqdm

    if args.output:
        check_output_path(args.output, what="figure")
    source = args.map
    from chainsearch import datasets

    if source in datasets.REAL_HOUSES and not Path(source).exists():
        source = datasets.path("real", datasets.REAL_HOUSES[source][0], "map.yaml")
    with tqdm(total=2 + bool(args.output), desc="node map", unit="step", disable=None, leave=False) as bar:
        bar.set_postfix_str("reading the map")
        grid = OccupancyGrid.from_ros(source)
        bar.update()
        bar.set_postfix_str("skeleton and nodes")
        nm = build_node_map(grid, robot_radius=args.robot_radius, waypoint_spacing=args.spacing,
                            waypoints=args.waypoints)
        bar.update()
        if args.output:
            bar.set_postfix_str("drawing")
            plot_node_map(grid, nm, path=args.output)
            bar.update()
    kinds = Counter(k for _, k in nm.nodes(data="kind"))
    frontier = sum(1 for _, f in nm.nodes(data="frontier") if f)
    print(f"{args.map}: {grid!r}")
    print(f"node map: {nm.number_of_nodes()} nodes ({', '.join(f'{v} {k}' for k, v in sorted(kinds.items()))}), "
          f"{nm.number_of_edges()} edges, {frontier} frontier nodes")
    if args.output:
        print(f"wrote {args.output}")
    return 0


def _progress(robot, searcher, det) -> None:
    x, y, yaw = robot.pose
    cats = ", ".join(sorted(det.categories)) or "-"
    print(f"\r  t={robot.time_s:6.1f} s  at ({x:5.2f}, {y:5.2f})  replans {searcher.replans:3d}  sees: {cats[:60]:<60}",
          end="", flush=True)


def _run_search(house, target, method, seed, time_limit, plot, quiet=False, start=None, backend=None, intro="",
                params=None, options=()):
    from chainsearch._utils import check_output_path
    from chainsearch.search import run_trial
    from chainsearch.search.plot import plot_trial

    from chainsearch.search.simulation import check_trial

    if plot:
        check_output_path(plot, what="figure")
    options = dict(options)
    check_trial(house, target=target, method=method, start=start, params=params, options=options)  # before any output
    if intro:
        print(intro)
    print(f"{house!r}")
    print(_backend_line(backend))
    print(f"searching for {target!r} with {method!r} (time limit {time_limit:.0f} s"
          + "".join(f", {k}={v!r}" for k, v in options.items()) + ")")
    live = None if quiet or not sys.stdout.isatty() else True   # the live line only on a terminal
    r = run_trial(house, target=target, method=method, seed=seed, time_limit=time_limit, start=start,
                  backend=backend, params=params, on_look=None if live is None else _progress, options=options)
    if live is not None:
        print()
    print(f"{'found' if r.found else 'not found'}: {r.time_s:.1f} s simulated, path {r.path_length_m:.1f} m, "
          f"{r.area_m2:.1f} m^2 of floor seen, {r.replans} replans, {r.compute_s:.1f} s of computing")
    if plot:
        plot_trial(house, r, path=plot)
        print(f"wrote {plot}")
    return 0


def _cmd_search(args: argparse.Namespace) -> int:
    house = _house(args.house)
    return _run_search(house, args.target, args.method, args.seed, args.time_limit, args.plot, backend=args.backend,
                       start=args.start, params=args.params, options=args.option)


def _cmd_rerun(args: argparse.Namespace) -> int:
    from chainsearch.experiments.runner import trial_plan

    house = _house(args.house)
    plan = trial_plan(house, args.trial, seed=args.seed, targets=args.targets)
    print(f"trial {args.trial} of {house.name} (experiment seed {args.seed}): target {plan['target']!r}, "
          f"start ({plan['start'][0]:.3f}, {plan['start'][1]:.3f}, {plan['start'][2]:.3f}), seed {plan['seed']}")
    return _run_search(house, plan["target"], args.method, plan["seed"], args.time_limit, args.plot,
                       quiet=args.quiet, start=plan["start"], backend=args.backend, params=args.params,
                       options=args.option)


def _cmd_record(args: argparse.Namespace) -> int:
    from chainsearch.search.bags import record

    house = _house(args.house)
    r = record(house, args.bag, target=args.target, method=args.method, seed=args.seed,
               time_limit=args.time_limit, start=args.start, params=args.params, backend=args.backend,
               options=dict(args.option) or None)
    status = {"reported": "found", "time limit": "timed out"}.get(r.stopped, "exhausted")
    print(f"{house!r}")
    print(f"recorded {r.frames} frames of a search for {args.target!r} with {args.method!r}: "
          f"{status} at {r.time_s:.1f} s")
    print(f"wrote {args.bag}")
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    from chainsearch.search.bags import replay

    r = replay(args.bag, target=args.target, method=args.method, seed=args.seed, params=args.params,
               output=args.output, table=args.table, plot=args.plot)
    last = r.decisions[-1]
    print(f"replayed {len(r.decisions)} frames of {args.bag} for {r.settings['target']!r} with "
          f"{r.settings['method']!r}: {last.status} ({last.reason}) at {r.times[-1]:.1f} s")
    for out in (args.output, args.table, args.plot):
        if out:
            print(f"wrote {out}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from chainsearch import datasets

    house = datasets.house("eval-s0-00")
    intro = ("chainsearch demo: a robot in a house it has never seen looks for a toothbrush,\n"
             "with the paper's method (chain-graph model, Suwa-Todo sampling, ant-colony planning)\n")
    return _run_search(house, "toothbrush", "chain-graph", 3, 300.0, args.plot, intro=intro, params=args.params)


def _cmd_experiment(args: argparse.Namespace) -> int:
    import glob
    import time

    from chainsearch import datasets
    from chainsearch._utils import atomic_write_bytes, check_output_path
    from chainsearch.experiments import plot_times, run, summary

    # every output is checked before the first trial: a run of hours must not end in a traceback
    # (``run`` checks the checkpoint itself)
    outputs = [(p, w) for p, w in ((args.output, "table"), (args.figure, "figure"), (args.checkpoint, "checkpoint")) if p]
    same = [(a, b) for i, (a, _) in enumerate(outputs) for b, _ in outputs[i + 1:]
            if Path(a).resolve() == Path(b).resolve()]
    if same:
        both = ", ".join(w for p, w in outputs if Path(p).resolve() == Path(same[0][0]).resolve())
        raise OutputError(f"{same[0][0]}: given as two outputs ({both}); each output needs a file of its own")
    for path, what in ((args.output, "table"), (args.figure, "figure")):
        if path:
            check_output_path(path, what=what)
    patterns = args.houses or [str(datasets.path("houses", "eval") / "*.json")]
    files = sorted({f for p in patterns
                    for f in (datasets.house_names(p) if p in datasets.HOUSE_KINDS else glob.glob(p) or [p])})
    houses = [_house(f) for f in files]
    methods = args.methods

    options = dict(args.option)

    def header(left: int) -> None:
        where = "on the dask cluster" if args.scheduler else f"{args.jobs} jobs"
        print(f"{len(houses)} houses x {args.trials} trials x {len(methods)} methods ({', '.join(methods)}), "
              f"{where}, time limit {args.time_limit:.0f} s"
              + (f", options {', '.join(f'{k}={v!r}' for k, v in options.items())}" if options else ""))
        print(_backend_line(args.backend))

    t0 = time.perf_counter()
    with _scheduler(args.scheduler) as jobs:
        df = run(houses, methods=methods, n_trials=args.trials, seed=args.seed, targets=args.targets, n_jobs=jobs or args.jobs,
                 time_limit=args.time_limit, checkpoint=args.checkpoint, backend=args.backend, params=args.params,
                 progress=sys.stderr.isatty(), on_start=header, **options)
    wall = time.perf_counter() - t0
    if args.output:
        import io

        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        atomic_write_bytes(args.output, buf.getvalue())
        print(f"wrote {args.output}")
    table = summary(df)
    with _wide_tables():
        print(table.round(3).to_string())
    if args.figure:
        plot_times(df, path=args.figure, time_limit=args.time_limit)
        print(f"wrote {args.figure}")
    print(f"wall time {wall / 60:.1f} min")
    return 0


@contextlib.contextmanager
def _scheduler(address: str | None):
    """Where ``chainsearch experiment --scheduler`` runs the trials: a dask cluster through
    joblib's dask backend (yields the ``n_jobs`` to use: every worker), or here (yields None)."""
    if not address:
        yield None
        return
    distributed = optional_module("dask.distributed", extra="cluster", what="--scheduler")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    from joblib import parallel_config

    with contextlib.ExitStack() as stack:
        if address.startswith("local:"):
            n = int(address.split(":", 1)[1])
            cluster = stack.enter_context(LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                       dashboard_address=":0"))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(address, timeout=10))
            except OSError as exc:
                raise OptionError(f"--scheduler: no dask scheduler at {address!r} ({exc})") from None
        print(f"dask scheduler {client.scheduler_info().get('address', address)}, "
              f"{len(client.scheduler_info().get('workers', {}))} workers")
        stack.enter_context(parallel_config(backend="dask"))
        yield -1


def _scheduler_address(text: str) -> str:
    if text.startswith("local:"):
        n = text.split(":", 1)[1]
        if not n.isdigit() or int(n) < 1:
            raise argparse.ArgumentTypeError(f"expected local:N with N workers >= 1, got {text!r}")
    elif "://" not in text:
        raise argparse.ArgumentTypeError(f"expected a scheduler address such as tcp://host:8786, or local:N, got {text!r}")
    return text


def _wide_tables():
    import pandas as pd

    return pd.option_context("display.width", 200, "display.max_columns", 20)


class _Help(argparse.HelpFormatter):
    """Every option's default in its help line, where it has one and the help does not say it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if ("default" not in text and action.option_strings and not action.required
                and not any(action.default is v for v in (None, False, argparse.SUPPRESS))
                and action.default != []):
            text += " (default: %(default)s)"
        return text


class _Once(argparse._StoreAction):
    """A flag that takes one value: given twice, it is refused (argparse would keep the last silently)."""

    def __call__(self, parser, namespace, values, option_string=None):
        given = namespace.__dict__.setdefault("_given", set())
        if self.dest in given:
            parser.error(f"argument {'/'.join(self.option_strings)}: given more than once; give it once")
        given.add(self.dest)
        super().__call__(parser, namespace, values, option_string)


def _sub(sub, name: str, help: str):
    p = sub.add_parser(name, help=help, description=help[0].upper() + help[1:] + ".", formatter_class=_Help)
    p.register("action", None, _Once)   # every one-value flag of the command: once
    return p


def build_parser() -> argparse.ArgumentParser:
    """The command's argument parser: one sub-command per job, each with its own ``--help``."""
    from chainsearch import __version__
    from chainsearch.inference.sampling import samplers
    from chainsearch.search.searcher import methods

    method_names = ", ".join(methods())
    backends = ("embree", "numpy")
    parser = argparse.ArgumentParser(prog="chainsearch", description=__doc__.split("\n")[0],
                                     epilog="Run 'chainsearch COMMAND --help' for the options of one command.")
    parser.add_argument("--version", action="version", version=f"chainsearch {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = _sub(sub, "marginals", "exact posterior marginals of a model file (a JSON or YAML document)")
    p.add_argument("model", help="model document (.json, .yaml)")
    p.add_argument("-e", "--evidence", nargs="+", action="extend", default=[], metavar="VAR=STATE",
                   help="observed states (repeatable: the states of every -e are taken)")
    p.add_argument("-v", "--variables", nargs="+", action="extend", default=None, metavar="VAR",
                   help="only these variables (default: all; repeatable)")
    p.set_defaults(func=_cmd_marginals)

    p = _sub(sub, "compare-samplers", "run several MCMC samplers on a model file and tabulate them")
    p.add_argument("model", help="model document (.json, .yaml)")
    p.add_argument("-s", "--samplers", nargs="+", action="extend", default=None, metavar="NAME",
                   help=f"sampler names, from: {', '.join(samplers())} (default: all registered)")
    p.add_argument("-e", "--evidence", nargs="+", action="extend", default=[], metavar="VAR=STATE",
                   help="observed states (repeatable: the states of every -e are taken)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("-n", "--n-samples", type=_positive_int, default=None,
                       help="draws per chain (default: 2000 unless --budget is given)")
    group.add_argument("-b", "--budget", type=_positive_float, default=None, metavar="SECONDS",
                       help="sampling time per sampler, instead of a number of draws")
    p.add_argument("--chains", type=_positive_int, default=4, help="chains per sampler")
    p.add_argument("--seed", type=_non_negative_int, default=0, help="random seed")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="trace and autocorrelation plots")
    p.add_argument("--variable", default=None, help="the variable to plot (default: the most uncertain)")
    p.set_defaults(func=_cmd_compare_samplers)

    p = _sub(sub, "fit", "fit search-model parameters by counting labelled image pairs")
    p.add_argument("pairs", nargs="+", help="labelled-pair files (.csv, .parquet); several are merged")
    p.add_argument("-o", "--output", required=True, metavar="FILE.json", help="parameter file to write")
    p.add_argument("--pseudocount", type=_positive_float, default=1.0, help="added to every count")
    p.set_defaults(func=_cmd_fit)

    p = _sub(sub, "show", "print a parameter file readably")
    p.add_argument("params", help="parameter file (.json)")
    p.add_argument("--top", type=_positive_int, default=5, help="objects listed per room")
    p.set_defaults(func=_cmd_show)

    p = _sub(sub, "nodemap", "build the node map of a ROS map file and draw it")
    p.add_argument("map", help="ROS map_server YAML file, or aws-small-house or aws-bookstore for a shipped real map")
    p.add_argument("-o", "--output", default=None, metavar="FILE.png", help="draw the node map here")
    p.add_argument("--robot-radius", type=_positive_float, default=0.2, help="metres")
    p.add_argument("--spacing", type=_positive_float, default=1.5, help="waypoint spacing in metres")
    p.add_argument("--waypoints", choices=("even", "anchored"), default="even",
                   help="waypoints spaced evenly along each edge, or anchored at whole spacings from its "
                        "more lasting end (default: even)")
    p.set_defaults(func=_cmd_nodemap)

    def trial_options(p, *, start: bool) -> None:
        p.add_argument("--method", type=_method, default="chain-graph", help=f"one of: {method_names}")
        p.add_argument("--params", type=_params, default=None, metavar="FILE.json",
                       help=_PARAMS_HELP)
        if start:
            p.add_argument("--start", type=_start, default=None, metavar="X,Y,YAW",
                           help="start pose in metres and radians (default: a free pose drawn from the seed)")
        p.add_argument("--time-limit", type=_positive_float, default=600.0, help="simulated seconds")
        p.add_argument("--backend", choices=backends, default=None,
                       help="ray casting, one of: embree, numpy (default: embree if installed)")
        p.add_argument("--option", type=_option, action="append", default=[], metavar="NAME=VALUE",
                       help="a method option, e.g. region=16 (repeatable; the method must take it)")

    p = _sub(sub, "search", "run one search trial in a house")
    p.add_argument("--house", required=True, help="house spec (.json) or a shipped house's name, e.g. eval-s0-00")
    p.add_argument("--target", required=True, help="object category to find")
    p.add_argument("--seed", type=_non_negative_int, default=0, help="random seed")
    trial_options(p, start=True)
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw the search here")
    p.set_defaults(func=_cmd_search)

    p = _sub(sub, "rerun", "rerun one trial of an experiment by its house and trial number")
    p.add_argument("--house", required=True, help="house spec (.json) or a shipped house's name, e.g. eval-s3-05")
    p.add_argument("--trial", required=True, type=_non_negative_int, help="the trial number of the table's row")
    p.add_argument("--seed", type=_non_negative_int, default=0, help="the experiment's seed")
    p.add_argument("--targets", type=_targets, default="objects", help=_TARGETS_HELP)
    trial_options(p, start=False)
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw the search here")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_cmd_rerun)

    p = _sub(sub, "record", "run one simulated search and write it as a ROS 2 bag")
    p.add_argument("house", help="house spec (.json) or a shipped house's name (eval-s0-00, aws-small-house, aws-bookstore)")
    p.add_argument("bag", help="the bag directory to create")
    p.add_argument("--target", required=True, help="object category to find")
    p.add_argument("--seed", type=_non_negative_int, default=0, help="random seed (the world's and the searcher's)")
    trial_options(p, start=True)
    p.set_defaults(func=_cmd_record)

    p = _sub(sub, "replay", "feed a ROS 2 bag's frames to a searcher and write its decisions")
    p.add_argument("bag", help="a bag with /map, /pose and /detections (chainsearch record writes one)")
    p.add_argument("--target", default=None, help="object category to find (default: the recorded one)")
    p.add_argument("--method", type=_method, default=None, help=f"one of: {method_names} (default: the recorded one)")
    p.add_argument("--seed", type=_non_negative_int, default=None, help="the searcher's seed (default: the recorded one)")
    p.add_argument("--params", type=_params, default=None, metavar="FILE.json",
                   help=_PARAMS_HELP)
    p.add_argument("-o", "--output", default=None, metavar="DIR", help="write the frames and decisions as a new bag")
    p.add_argument("--table", default=None, metavar="FILE.csv", help="write one row per frame")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw the searcher's view at the end")
    p.set_defaults(func=_cmd_replay)

    p = _sub(sub, "experiment", "many trials over houses and methods: Tables 1-2 and Fig. 4")
    p.add_argument("--houses", nargs="+", action="extend", default=None, metavar="HOUSE",
                   help="house specs, glob patterns, shipped house names or kinds (eval, train, eval-floors, train-floors; default: the 60 shipped evaluation houses)")
    p.add_argument("--trials", type=_positive_int, default=10, help="trials per house")
    p.add_argument("--targets", type=_targets, default="objects", help=_TARGETS_HELP)
    p.add_argument("--methods", type=_methods, default="chain-graph,coverage,random,oracle",
                   help=f"comma-separated, from: {method_names}")
    p.add_argument("--jobs", type=_jobs, default=1, help="parallel jobs, or -1 for all cores")
    p.add_argument("--seed", type=_non_negative_int, default=0, help="the experiment's seed")
    p.add_argument("--params", type=_params, default=None, metavar="FILE.json",
                   help=_PARAMS_HELP)
    p.add_argument("--time-limit", type=_positive_float, default=600.0, help="simulated seconds per trial")
    p.add_argument("--backend", choices=backends, default=None,
                   help="ray casting, one of: embree, numpy (default: embree if installed)")
    p.add_argument("--checkpoint", default=None, metavar="FILE.jsonl",
                   help="append finished trials here and skip those already in it")
    p.add_argument("-o", "--output", default=None, metavar="FILE.parquet", help="write the table of trials here")
    p.add_argument("--figure", default=None, metavar="FILE.png", help="the search-time histograms (Fig. 4)")
    p.add_argument("--option", type=_option, action="append", default=[], metavar="NAME=VALUE",
                   help="a method option for every method that takes it, e.g. pairwise=learned (repeatable)")
    p.add_argument("--scheduler", type=_scheduler_address, default=None, metavar="ADDRESS",
                   help="run the trials on a dask cluster: its scheduler's address (tcp://host:8786), "
                        "or local:N for a local cluster of N worker processes")
    p.set_defaults(func=_cmd_experiment)

    p = _sub(sub, "demo", "the main job: a search in a shipped house, with a picture")
    p.add_argument("--plot", default="demo-search.png", metavar="FILE.png", help="draw the search here")
    p.add_argument("--params", type=_params, default=None, metavar="FILE.json",
                   help=_PARAMS_HELP)
    p.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``chainsearch`` command; returns the exit status.

    Bad input ends in one line on stderr and status 2, never a traceback; Ctrl-C in one line and
    status 130 (an experiment's checkpoint keeps every finished trial).
    """
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ChainsearchError as exc:
        # after a live progress line (a terminal only), start on a new line
        live = getattr(args, "command", "") in ("search", "demo", "rerun") and sys.stdout.isatty()
        print(f"\nchainsearch: error: {exc}" if live else f"chainsearch: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        kept = " (the finished trials are kept in the checkpoint)" if getattr(args, "checkpoint", None) else ""
        print(f"\nchainsearch: interrupted{kept}", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
