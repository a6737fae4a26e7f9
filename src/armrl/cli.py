"""The ``armrl`` command line: thin click commands that parse, call the library, print.

Errors the user caused are ``ArmrlError``s raised by the library; :func:`main`
prints them as one line ``armrl: error: ...`` and exits 2 (``--debug`` shows
the traceback).
"""

from __future__ import annotations

import sys
import traceback
from pathlib import Path

import click

from armrl import __version__
from armrl.errors import ArmrlError

EPILOG_SAMPLE = """\b
Examples:
  armrl sample --env arm --param resistance=3.0 --param goal=0.0792 \\
      --n 3000 --episode-steps 10 --seed 0 -o random.parquet
  armrl sample --env cartpole --param pole_mass=0.1 --param discrete=true \\
      --policy expert.joblib --n 3000 -o expert.parquet
"""
EPILOG_RUN = """\b
Examples:
  armrl run configs/quickstart.yaml
  armrl run configs/quickstart.yaml --dry-run
  armrl run configs/quickstart.yaml --only random --force
  armrl run configs/quickstart.yaml --jobs 2 --backend dask
"""


class Output:
    """Where a command prints: results on stdout, progress and notes on stderr."""

    def __init__(self, verbose: int, quiet: bool) -> None:
        self.verbose, self.quiet = verbose, quiet
        self.bar = not quiet and sys.stderr.isatty()

    def result(self, text: str) -> None:
        if not self.quiet:
            click.echo(text)

    def detail(self, text: str) -> None:
        if self.verbose and not self.quiet:
            click.echo(text)

    def progress(self, label: str, done: int, total: int) -> None:
        """A one-line progress bar, on a terminal only."""
        if not self.bar:
            return
        width = 30
        filled = int(width * done / max(total, 1))
        line = f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label}"
        click.echo(line[: 100].ljust(100), nl=done >= total, err=True)


class ArmrlGroup(click.Group):
    """The command group; its ``main`` turns user errors into one line and exit code 2."""

    def main(self, args=None, prog_name=None, **kwargs):
        args = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in args
        kwargs.pop("standalone_mode", None)
        try:
            code = super().main(args=args, prog_name=prog_name or "armrl",
                                standalone_mode=False, **kwargs)
        except click.UsageError as exc:
            hint = f" (see 'armrl {exc.ctx.info_name} --help')" if exc.ctx and exc.ctx.parent \
                else ""
            _fail(exc.format_message() + hint, 2, debug)
        except (click.Abort, KeyboardInterrupt):
            _fail("interrupted", 130, debug)
        except ArmrlError as exc:
            _fail(str(exc), exc.exit_code, debug)
        sys.exit(code if isinstance(code, int) else 0)


def _env_options(f):
    f = click.option("--param", "params", multiple=True, metavar="KEY=VALUE",
                     help="Environment parameter (repeatable), e.g. resistance=3.0.")(f)
    f = click.option("--env", "env_name", required=True,
                     help="Environment: arm, cartpole, mountaincar or gym:<id>.")(f)
    return f


_seed = click.option("--seed", type=int, default=0, show_default=True, help="Random seed.")
_gamma = click.option("--gamma", type=float, default=None,
                      help="Discount [default: the domain's].")


def _common(f):
    f = click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")(f)
    f = click.option("-v", "--verbose", count=True, help="Print more (repeat for more).")(f)
    return f


@click.group(cls=ArmrlGroup,
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="armrl")
@click.option("--debug", is_flag=True, help="Show tracebacks of errors.")
def cli(debug: bool) -> None:
    """armrl: learn control from human demonstrations and carry it from task to task.

    Each stage of the thesis pipeline is a subcommand reading and writing
    Parquet and joblib files; `armrl run MANIFEST.yaml` chains them make-style.
    """


@cli.command(epilog=EPILOG_SAMPLE)
@_env_options
@click.option("--n", "n", type=int, default=3000, show_default=True,
              help="Number of transitions (the last episode is cut there).")
@click.option("--episode-steps", type=int, default=None,
              help="Episode length limit [default: 10 random, the env's limit with --policy].")
@click.option("--start", type=click.Choice(["auto", "eval", "sampling"]), default="auto",
              show_default=True, help="Start states: the domain's sampling range (random "
              "samples) or evaluation range (policy rollouts).")
@click.option("--policy", type=click.Path(dir_okay=False), default=None,
              help="Roll out this policy artifact instead of random actions.")
@_seed
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Transitions Parquet file to write.")
@_common
def sample(env_name, params, n, episode_steps, start, policy, seed, output, verbose, quiet):
    """Write simulator transitions: uniform random actions, or rollouts of a policy."""
    from armrl.stages.sample import sample_to_file

    summary = sample_to_file(env_name, params, output, seed=seed, policy_path=policy,
                             n=n, episode_steps=episode_steps, start=start)
    Output(verbose, quiet).result(
        f"wrote {summary['transitions']} transitions ({summary['episodes']} episodes, "
        f"{summary['terminated']} reaching a terminal state) to {output}")


EPILOG_SYNTH = """\b
Examples:
  armrl synth-logs -o raw/                       # the thesis's 5 goals x 5 resistances x 10
  armrl synth-logs -o raw/ --goals 0.0528,0.1081 --resistances 3.0 --trials 5 --seed 1
"""
EPILOG_PREPROCESS = """\b
Examples:
  armrl preprocess raw/ -o demos.parquet
  armrl preprocess raw/ -o demos/ --split-by resistance,goal --on-error skip
  armrl preprocess raw/ -o demos.parquet --action net --window 10 --rate 200 --drop 30
"""


@cli.command("synth-logs", epilog=EPILOG_SYNTH)
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=True),
              help="Raw log folder to write (replaced whole; refused if it holds other data).")
@click.option("--goals", default=None, metavar="G1,G2,...",
              help="Goal positions, m [default: the thesis's 0.0528,0.0726,0.0792,0.1017,0.1081].")
@click.option("--resistances", default=None, metavar="K1,K2,...",
              help="Resistances, N s/m [default: the thesis's 0.0,0.5,1.5,2.5,3.0].")
@click.option("--trials", type=int, default=10, show_default=True,
              help="Trials per subject, goal and resistance.")
@click.option("--subjects", type=int, default=1, show_default=True, help="Simulated people.")
@click.option("--format", "fmt", type=click.Choice(["csv", "parquet"]), default="csv",
              show_default=True, help="Trial file format.")
@click.option("--angles", is_flag=True, help="Also log the joint angles q1..q3.")
@_seed
@_common
def synth_logs(output, goals, resistances, trials, subjects, fmt, angles, seed, verbose, quiet):
    """Write raw haptic logs of simulated people reaching for goals (synthetic)."""
    from armrl.stages.synth_logs import synth_logs_command

    values = {"trials": trials, "subjects": subjects, "format": fmt, "angles": angles,
              "seed": seed}
    values.update({k: v for k, v in (("goals", goals), ("resistances", resistances)) if v})
    summary = synth_logs_command(output, **values)
    out = Output(verbose, quiet)
    out.result(summary.render())


@cli.command(epilog=EPILOG_PREPROCESS)
@click.argument("raw_dir", type=click.Path(file_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(),
              help="Demonstrations Parquet file (a folder with --split-by).")
@click.option("--action", type=click.Choice(["applied", "net"]), default="applied",
              show_default=True, help="applied: m*xddot + k*xdot; net: m*xddot (the thesis's).")
@click.option("--window", type=int, default=10, show_default=True,
              help="Moving-average window (raw samples).")
@click.option("--rate", type=float, default=200.0, show_default=True, help="Output rate, Hz.")
@click.option("--drop", type=int, default=30, show_default=True,
              help="Steps dropped at the start of each trial (reaction time).")
@click.option("--on-error", type=click.Choice(["fail", "skip"]), default="fail",
              show_default=True, help="Stop at a bad trial, or skip it and report why.")
@click.option("--split-by", default="", metavar="COL1,COL2",
              help="Write one file per group, e.g. resistance,goal.")
@click.option("--sample-rate", type=float, default=1000.0, show_default=True,
              help="Rate of the raw logs, Hz.")
@click.option("--mass", type=float, default=0.0843, show_default=True, help="Pen mass, kg.")
@click.option("--l1", type=float, default=0.215, show_default=True, help="Link 1 length, m.")
@click.option("--l2", type=float, default=0.170, show_default=True, help="Link 2 length, m.")
@click.option("--home", default="0,0,0", show_default=True, metavar="Q1,Q2,Q3",
              help="Joint angles at the start of a trial when the log has none, rad.")
@_common
def preprocess(raw_dir, output, action, window, rate, drop, on_error, split_by, sample_rate,
               mass, l1, l2, home, verbose, quiet):
    """Turn raw haptic logs (joint velocities at 1 kHz) into demonstration transitions."""
    from armrl.stages.preprocess import preprocess_command

    extra = {"split_by": split_by} if split_by else {}
    report = preprocess_command(raw_dir, output, action=action, window=window, rate=rate,
                                drop=drop, on_error=on_error, sample_rate=sample_rate,
                                mass=mass, l1=l1, l2=l2, home=home, **extra)
    out = Output(verbose, quiet)
    out.result(report.render())
    paths = report.outputs
    out.result(f"wrote {paths[0]}" if len(paths) == 1 else
               f"wrote {len(paths)} files to {Path(output)}")


@cli.command(epilog=EPILOG_RUN)
@click.argument("manifest", type=click.Path(dir_okay=False))
@click.option("--dry-run", is_flag=True, help="Say what would run; run nothing.")
@click.option("--force", is_flag=True, help="Re-run the selected stages even if up to date.")
@click.option("--only", multiple=True, metavar="STAGE",
              help="Run only this stage (name, or TASK/STAGE; repeatable).")
@click.option("--jobs", "-j", type=int, default=1, show_default=True,
              help="Independent stages run in parallel on this many workers.")
@click.option("--backend", type=click.Choice(["loky", "dask"]), default="loky",
              show_default=True, help="Parallel backend.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Dask scheduler address (with --backend dask; default a local cluster).")
@_common
def run(manifest, dry_run, force, only, jobs, backend, scheduler, verbose, quiet):
    """Run a manifest's task sequence, re-running only what changed."""
    from armrl.pipeline import run as run_manifest

    out = Output(verbose, quiet)
    report = run_manifest(manifest, force=force, only=only, dry_run=dry_run, jobs=jobs,
                          backend=backend, scheduler=scheduler, progress=out.progress)
    for node in report.planned:
        out.result(f"would run  {node.node_id}  ({'; '.join(node.reasons)})")
    for nid in report.ran:
        out.result(f"ran        {nid}  ({'; '.join(report.reasons[nid])})")
    for nid in report.skipped:
        out.detail(f"up to date {nid}")
    for nid, why in report.failed.items():
        click.echo(f"armrl: error: {nid}: {why}", err=True)
    for nid in report.blocked:
        click.echo(f"armrl: error: {nid}: not run (an upstream stage failed)", err=True)
    if dry_run:
        out.result(f"{len(report.planned)} would run, {len(report.skipped)} up to date")
    else:
        out.result(f"{len(report.ran)} run, {len(report.skipped)} up to date, "
                   f"{len(report.failed) + len(report.blocked)} failed")
    sys.exit(report.exit_code)


@cli.command()
@click.argument("manifest", type=click.Path(dir_okay=False))
@_common
def status(manifest, verbose, quiet):
    """Say for each task's stage whether it is up to date and, if not, why."""
    from armrl.pipeline import status as manifest_status

    out = Output(verbose, quiet)
    rows = manifest_status(manifest)
    width = max(len(r.node_id) for r in rows)
    for row in rows:
        why = f"  ({'; '.join(row.reasons)})" if row.reasons and row.reasons != [row.state] else ""
        out.result(f"{row.node_id.ljust(width)}  {row.state}{why}")
    stale = sum(r.state != "up to date" for r in rows)
    out.result(f"all {len(rows)} stages up to date" if not stale else
               f"{stale} of {len(rows)} stages need to run")


EPILOG_LEARN = """\b
Examples:
  armrl learn --env arm --param resistance=0.0 --param goal=0.0528 --reward true \\
      --learners 20 --cycles 500 --eval-episodes 10 --start random --seed 0 -o out/
  armrl learn --env cartpole --param pole_mass=0.1 --param discrete=true \\
      --reward reward.joblib --cycles 20 -o out/
"""


@cli.command(epilog=EPILOG_LEARN)
@_env_options
@click.option("--reward", default="true", show_default=True, metavar="REWARD.joblib|true",
              help="Reward to learn on: a reward artifact (from irl) or the true reward.")
@click.option("--learners", type=int, default=20, show_default=True,
              help="Independent learners, run in lockstep.")
@click.option("--cycles", type=int, default=500, show_default=True,
              help="Cycles of one learning episode + evaluation episodes.")
@click.option("--eval-episodes", type=int, default=10, show_default=True,
              help="Evaluation episodes per learner per cycle (true reward).")
@click.option("--start", type=click.Choice(["random", "zero"]), default="random",
              show_default=True, help="Start states: the domain's evaluation starts, or (0, 0).")
@_gamma
@click.option("--alpha-theta", type=float, default=None, help="Actor step size [domain's].")
@click.option("--alpha-w", type=float, default=None, help="Critic step size [domain's].")
@click.option("--alpha-v", type=float, default=None, help="Baseline step size [domain's].")
@click.option("--sigma", type=float, default=None, help="Exploration noise std [domain's].")
@click.option("--bins", default=None, metavar="B1,B2,...",
              help="Tabular basis bins per state dimension [domain's, e.g. 12,12].")
@click.option("--bias", default=None, type=click.Path(dir_okay=False),
              help="Bias the policy gradient toward this policy (Alg. 6.2, eq. 6.6).")
@click.option("--models", "library", default=None, type=click.Path(file_okay=False),
              help="Model library: match, solve and bias as Alg. 6.1 (writes bias.parquet).")
@click.option("--schedule", default="pow2", show_default=True,
              help="When each learner runs the matching: pow2 (steps 1, 2, 4, ...) or every:N.")
@click.option("--bias-critic", is_flag=True,
              help="Also bias the critic toward the one kept with the biasing policy.")
@click.option("--world-reward", type=click.Choice(["model", "own"]), default="model",
              show_default=True,
              help="With --models: label the matched world's samples with the matched reward "
                   "model (Alg. 6.3) or the learner's own reward (beyond the thesis).")
@click.option("--actor-warmup", type=int, default=0, show_default=True,
              help="Learning steps per learner that update only the critic (beyond the "
                   "thesis; for learners biased toward a policy).")
@click.option("--w-input", type=float, default=0.01, show_default=True,
              help="Biasing rate at the start (eq. 6.3).")
@click.option("--w-decay", type=float, default=0.001, show_default=True,
              help="Decay of the biasing rate per learning step (eq. 6.3).")
@_seed
@click.option("-o", "--output", required=True, type=click.Path(file_okay=False),
              help="Folder for curve.parquet, policy_best/final.joblib, trajectories.parquet.")
@_common
def learn(env_name, params, reward, learners, cycles, eval_episodes, start, gamma, alpha_theta,
          alpha_w, alpha_v, sigma, bins, bias, library, schedule, bias_critic, world_reward,
          actor_warmup, w_input, w_decay, seed, output, verbose, quiet):
    """Learn policies with COPDAC-Q deterministic policy gradient (tabular basis)."""
    from armrl.stages.learn import learn_to_folder

    out = Output(verbose, quiet)
    summary = learn_to_folder(
        env_name, params, output, reward_path=reward, seed=seed, bias_path=bias,
        library_path=library, progress=lambda done, total: out.progress("cycles", done, total),
        w_input=w_input, w_decay=w_decay, schedule=schedule, bias_critic=bias_critic,
        world_reward=world_reward, actor_warmup=actor_warmup,
        learners=learners, cycles=cycles, eval_episodes=eval_episodes, start=start,
        gamma=gamma, alpha_theta=alpha_theta, alpha_w=alpha_w, alpha_v=alpha_v, sigma=sigma,
        bins=bins)
    out.result(f"last {summary['last_window']} cycles: mean return "
               f"{summary['last_mean_return']:.1f}, success {summary['last_success_rate']:.0%}; "
               f"best {summary['best_return']:.1f} (learner {summary['best_learner']}, cycle "
               f"{summary['best_cycle']}); {summary['learn_steps_per_s']:,.0f} learning steps/s; "
               f"wrote {output}")


EPILOG_IRL = """\b
Examples:
  armrl irl --expert demos.parquet --random random.parquet --algorithm ct-csirl \\
      --gamma 0.99 --max-depth 20 -o reward.joblib
  armrl irl --expert expert.parquet --random random.parquet --algorithm d-csirl \\
      --features tabular -o reward.joblib
"""


@cli.command(epilog=EPILOG_IRL)
@click.option("--expert", required=True, type=click.Path(dir_okay=False),
              help="Expert transitions (demonstrations), Parquet.")
@click.option("--random", "random_", required=True, type=click.Path(dir_okay=False),
              help="Random transitions from the simulator, Parquet.")
@click.option("--algorithm", type=click.Choice(["d-csirl", "t-csirl", "ct-csirl"]),
              default="ct-csirl", show_default=True, help="CSIRL variant (SPEC 4.3).")
@_gamma
@click.option("--max-depth", type=int, default=20, show_default=True,
              help="Depth limit of the score and reward trees.")
@click.option("--min-leaf", type=int, default=None,
              help="Smallest leaf of the score and reward trees [default: 50, except 5 for "
              "t-csirl's score tree].")
@click.option("--features", type=click.Choice(["raw", "tabular"]), default="raw",
              show_default=True, help="D-CSIRL features: raw states or the one-hot basis.")
@click.option("--preference/--no-preference", default=None,
              help="Heuristic expert preference, Alg. 4.2 [default: on for d-/t-csirl].")
@_seed
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Reward artifact to write (.joblib).")
@_common
def irl(expert, random_, algorithm, gamma, max_depth, min_leaf, features, preference, seed,
        output, verbose, quiet):
    """Learn a reward from demonstrations with cascaded supervised IRL."""
    from armrl.stages.irl import irl_command

    report = irl_command(expert, random_, output, seed=seed, algorithm=algorithm, gamma=gamma,
                         max_depth=max_depth, min_samples_leaf=min_leaf, features=features,
                         preference=preference)
    out = Output(verbose, quiet)
    ll = report["score_held_out_log_likelihood"]
    sizes = "; ".join(f"{k.replace('_', ' ')}: depth {v['depth']}, {v['leaves']} leaves"
                      for k, v in report.items() if k.endswith("_tree"))
    out.result(f"{algorithm}: {report['expert_transitions']} expert + "
               f"{report['random_transitions']} random transitions, gamma {report['gamma']}")
    out.result(f"  score held-out log-likelihood per sample: "
               f"{'n/a' if ll is None else f'{ll:.4f}'} (train "
               f"{report['score_train_log_likelihood']:.4f})")
    out.result(f"  reward range [{report['reward_range'][0]:.4g}, "
               f"{report['reward_range'][1]:.4g}], fit RMSE {report['reward_fit_rmse']:.4g}"
               + (f"; {sizes}" if sizes else ""))
    out.result(f"  wrote {output} ({report['fit_time_s']:.2f} s)")


EPILOG_FQI = """\b
Examples:
  armrl fqi --samples random.parquet --samples expert.parquet --reward reward.joblib \\
      --gamma 0.99 --n-init 100 --n-fqi 5 --max-depth 30 -o fqi/
  armrl fqi --samples random.parquet --reward true --ensemble 50 --jobs 2 -o fqi/
"""


@cli.command(epilog=EPILOG_FQI)
@click.option("--samples", multiple=True, required=True, type=click.Path(dir_okay=False),
              help="Transitions (repeatable: random and expert samples are joined).")
@click.option("--reward", default=None, metavar="REWARD.joblib|true",
              help="Relabel rewards with a reward artifact or the true reward "
              "[default: the samples' own].")
@_gamma
@click.option("--n-init", type=int, default=100, show_default=True,
              help="Iterations of Alg. 5.3 (state-only trees).")
@click.option("--n-fqi", type=int, default=5, show_default=True,
              help="Q-MAX backups of Alg. 5.4.")
@click.option("--max-depth", type=int, default=30, show_default=True)
@click.option("--min-leaf", type=int, default=None,
              help="Smallest leaf of the Q-trees [default: 5 for one tree (1 overfits), 1 for "
              "an ensemble (fully grown extra-trees)].")
@click.option("--ensemble", type=int, default=1, show_default=True,
              help="1: one tree (binary splits by default); N: N averaged extra-trees.")
@click.option("--split", type=click.Choice(["binary", "ternary"]), default="binary",
              show_default=True, help="Q-tree splits (ternary: the thesis's; see docs/fqi.md).")
@click.option("--rule", type=click.Choice(["data", "midpoint", "uniform"]), default="data",
              show_default=True, help="pi_tree's action in its best interval: the mean sample "
              "action of the best leaf, the midpoint, or uniform.")
@click.option("--tol-changed", type=float, default=0.0, show_default=True,
              help="Stop early when the greedy actions changed on at most this fraction...")
@click.option("--tol-residual", type=float, default=0.0, show_default=True,
              help="...and the RMS Bellman residual is at most this.")
@click.option("--bins", default=None, metavar="B1,B2,...",
              help="pi_tabular's basis [default: the domain's learner basis].")
@click.option("--jobs", "-j", type=int, default=1, show_default=True,
              help="Workers fitting an ensemble's trees.")
@_seed
@click.option("-o", "--output", required=True, type=click.Path(file_okay=False),
              help="Folder for pi_tree.joblib, pi_tabular.joblib, iterations.parquet, "
              "summary.json.")
@_common
def fqi(samples, reward, gamma, n_init, n_fqi, max_depth, min_leaf, ensemble, split, rule,
        tol_changed, tol_residual, bins, jobs, seed, output, verbose, quiet):
    """Fitted Q-Iteration with continuous actions on regression trees (Ch. 5)."""
    from armrl.stages.fqi import fqi_command

    out = Output(verbose, quiet)
    summary = fqi_command(
        list(samples), output, reward=reward, seed=seed,
        progress=lambda done, total: out.progress("iterations", done, total), gamma=gamma,
        n_init=n_init, n_fqi=n_fqi, max_depth=max_depth, min_leaf=min_leaf, ensemble=ensemble,
        split=split, rule=rule, tol_changed=tol_changed, tol_residual=tol_residual, bins=bins,
        n_jobs=jobs)
    last = summary["last"]
    out.result(f"{summary['iterations']} iterations on {summary['transitions']} transitions in "
               f"{summary['time_s']:.1f} s; last Q-model {last['nodes']} nodes, depth "
               f"{last['depth']}, Bellman residual {last['bellman_residual']:.4g}; wrote {output}")


EPILOG_MODELS = """\b
Examples:
  armrl models add lib/ --samples k3.0.parquet --reward reward.joblib --name k3.0
  armrl models add lib/ --samples k0.0.parquet --kind transition --model lg --inputs 3
  armrl models match lib/ --samples a.parquet --samples b.parquet --kind transition --json
  armrl models show lib/
"""


@cli.group(epilog=EPILOG_MODELS)
def models():
    """Model lists of past tasks: add, match against new transitions, show (Ch. 6)."""


@models.command("add", epilog=EPILOG_MODELS)
@click.argument("library", type=click.Path(file_okay=False))
@click.option("--samples", multiple=True, required=True, type=click.Path(dir_okay=False),
              help="The task's transitions (repeatable).")
@click.option("--kind", type=click.Choice(["transition", "reward", "both"]), default="both",
              show_default=True, help="Which models to make and add.")
@click.option("--model", type=click.Choice(["lg-tree", "lg"]), default="lg-tree",
              show_default=True, help="Linear-Gaussian tree, or one linear-Gaussian.")
@click.option("--max-depth", type=int, default=3, show_default=True, help="lg-tree depth.")
@click.option("--inputs", type=int, default=None,
              help="lg: keep the best K inputs (best subset) [default: all].")
@click.option("--min-leaf", type=int, default=20, show_default=True,
              help="Smallest leaf of an lg-tree.")
@click.option("--reject-percentile", type=float, default=30.0, show_default=True,
              help="A batch whose median log-likelihood is below this percentile of the "
              "model's training ones is rejected (§7.2).")
@click.option("--max-size", type=int, default=10, show_default=True,
              help="Models per list (a new library).")
@click.option("--fixed-reward", is_flag=True,
              help="A new library with the §6.4 shortcut: no reward list, policies kept.")
@click.option("--name", default=None, help="Name in the lists [default: the first file's].")
@click.option("--reward", default=None, metavar="REWARD.joblib|true",
              help="Relabel the samples' rewards first.")
@click.option("--policy", default=None, type=click.Path(dir_okay=False),
              help="The task's best policy, kept with its transition model.")
@_seed
@_common
def models_add(library, samples, kind, model, max_depth, inputs, min_leaf, reject_percentile,
               max_size, fixed_reward, name, reward, policy, seed, verbose, quiet):
    """Make a task's models and add them to a library (created if absent; Alg. 6.4)."""
    from armrl.stages.models import models_add_command

    notes = models_add_command(library, list(samples), reward=reward, policy=policy,
                               seed=seed, kind=kind, model=model, max_depth=max_depth,
                               inputs=inputs, min_leaf=min_leaf,
                               reject_percentile=reject_percentile, max_size=max_size,
                               fixed_reward=fixed_reward, name=name)
    out = Output(verbose, quiet)
    for note in notes:
        out.result(note)


@models.command("match", epilog=EPILOG_MODELS)
@click.argument("library", type=click.Path(file_okay=False))
@click.option("--samples", multiple=True, required=True, type=click.Path(dir_okay=False),
              help="A batch of transitions to match (repeatable: one row each).")
@click.option("--kind", type=click.Choice(["transition", "reward"]), default="transition",
              show_default=True)
@click.option("--reward", default=None, metavar="REWARD.joblib|true",
              help="Relabel the batches' rewards first (reward matching).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@_common
def models_match(library, samples, kind, reward, as_json, verbose, quiet):
    """Print the matching matrix: batches x models (Tables 6.1-6.4)."""
    import json

    from armrl.stages.models import models_match_command

    matrix = models_match_command(library, list(samples), kind, reward)
    out = Output(verbose, quiet)
    out.result(json.dumps(matrix.as_dict()) if as_json else matrix.render())


@models.command("show")
@click.argument("library", type=click.Path(file_okay=False))
@_common
def models_show(library, verbose, quiet):
    """List a library's models, their sizes and what made them."""
    from armrl.stages.models import describe_library

    Output(verbose, quiet).result(describe_library(library))


@cli.command()
@_env_options
@click.option("--policy", required=True, type=click.Path(dir_okay=False),
              help="Policy artifact (from learn, fqi or models).")
@click.option("--episodes", type=int, default=100, show_default=True)
@click.option("--start", type=click.Choice(["random", "zero"]), default="random",
              show_default=True, help="Start states: the domain's evaluation starts, or (0, 0).")
@_seed
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (mean_return, success_rate, mean_steps, ...).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Write the evaluation episodes as transitions (Parquet).")
@_common
def evaluate(env_name, params, policy, episodes, start, seed, as_json, output, verbose, quiet):
    """Evaluate a saved policy on the true reward: return, success rate, steps."""
    import json

    from armrl.stages.evaluate import evaluate_to_files

    summary = evaluate_to_files(env_name, params, policy, seed=seed, trajectories=output,
                                episodes=episodes, start=start)
    out = Output(verbose, quiet)
    if as_json:
        out.result(json.dumps(summary, sort_keys=True))
    else:
        out.result(f"{summary['episodes']} episodes: mean return {summary['mean_return']:.2f} "
                   f"(min {summary['min_return']:.1f}, max {summary['max_return']:.1f}), "
                   f"success {summary['success_rate']:.0%}, mean steps "
                   f"{summary['mean_steps']:.1f}")


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False))
@click.option("-o", "--output", type=click.Path(file_okay=False), default=None,
              help="Folder for the PNG files and index.html [default: RUN_DIR/report].")
@_common
def report(run_dir, output, verbose, quiet):
    """Draw a run's learning curves and trajectories (PNG) and an HTML page."""
    from armrl.report import make_report

    files = make_report(run_dir, output)
    out = Output(verbose, quiet)
    for path in files:
        out.detail(str(path))
    out.result(f"wrote {len(files) - 1} pictures and {files[-1]}")


@cli.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@_common
def show(files, verbose, quiet):
    """Summarise transitions (.parquet) or artifacts (.joblib), checking them."""
    from armrl.io.describe import describe_file

    out = Output(verbose, quiet)
    for path in files:
        out.result(describe_file(path))


@cli.command()
@_common
def envs(verbose, quiet):
    """List the registered environments and their parameters."""
    from armrl.envs import ENVS

    out = Output(verbose, quiet)
    for name, entry in ENVS.items():
        out.result(f"{name}: {entry.help}")
        for p in entry.params:
            out.result(f"    {p.name} ({p.type.__name__}, default {p.default!r}): {p.help}")
    out.result("gym:<id>: any Gymnasium environment with Box spaces (needs gymnasium)")


def main() -> None:
    """Console-script entry point."""
    cli.main()


def _fail(message: str, code: int, debug: bool) -> None:
    if debug:
        traceback.print_exc()
    click.echo(f"armrl: error: {' '.join(message.split())}", err=True)
    sys.exit(code)
