"""The learners' and FQI's parameters (docs/design.md §8.3, §9), declared apart from the
code that runs them: the ``learn``, ``expert`` and ``fqi`` commands build their options from
these dataclasses without importing the learner (docs/design.md §14, "Start-up")."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

from armrl.envs.spaces import STARTS
from armrl.errors import ParameterError
from armrl.params import IF_SET, RUNTIME, Choice, Interval, Items, Pattern

if TYPE_CHECKING:
    import numpy as np

    from armrl.envs.core import ArmrlEnv

BASIS_KINDS = ("tabular", "tiles", "linear", "group_tiles")
"""The learner bases, the keys of :data:`armrl.rl.basis.BASES` (a test checks they agree)."""

SHAPINGS = ("none", "potential")
"""How the learner's reward is shaped (``DPGParams.shaping``)."""

ACTOR_STEPS = ("gradient", "natural")
"""How the actor steps (``DPGParams.actor``)."""

BASIS_DEFAULTS = {"basis": "tabular", "trace_decay": 0.0}
"""What a domain gets when its ``dpg_defaults`` names none: the thesis's one-hot grid and
TD(0) critic.  The chosen basis kind's own settings default to what its class declares
(:func:`armrl.rl.basis.settings_of`: 8 tilings of tiles).

A domain's ``dpg_defaults`` may name its default ``basis`` and, under ``"bases"``,
settings per basis kind that override the rest when that kind is used (e.g. wider tiles
than the one-hot grid's cells: ``{"bases": {"tiles": {"bins": (8, 8)}}}``), so that
``basis: tabular`` always gives the thesis's grid."""


@dataclass(frozen=True)
class DPGParams:
    """COPDAC-Q settings; ``None`` takes the domain's registered default (docs/design.md §8.3).

    Attributes
    ----------
    gamma : discount (default: the domain's).
    alpha_theta : actor step size (default: the domain's).
    alpha_w : critic step size (default: the domain's).
    alpha_v : baseline step size (default: the domain's).
    sigma : standard deviation of the Gaussian exploration noise (default: the domain's).
    bins : bins per state dimension of the basis (default: the domain's); with tiles,
        the tile width is one bin.
    clamp_theta : keep theta inside the action bounds (divided by the number of active
        features, so that mu(s) stays inside them); the linear basis is never clamped.
    basis : the state basis: ``tabular`` (the thesis's one-hot grid), ``tiles`` (tile
        coding, beyond the thesis; step sizes are divided by the number of tilings),
        ``linear`` (features linear in the normalised state, for many state dimensions;
        step sizes divided by d_s + 1) or ``group_tiles`` (tile coding of each of the
        domain's groups of state dimensions on its own, for many state dimensions; step
        sizes divided by the active tiles) (default: the domain's).
    tilings : the number of offset tilings of the tiles and group tiles bases (default:
        the domain's).
    shaping : ``"potential"``: learn on the reward plus gamma * Phi(s') - Phi(s), the
        domain's potential (Ng, Harada & Russell 1999: the same optimal policies; the reach
        task's, minus the steps to the goal at 0.1 m/s), evaluated on the true reward as
        always; ``"none"``: the reward alone (the thesis's) (default: the domain's).
    trace_decay : lambda of the critic's eligibility traces (TD(lambda) for w and v,
        beyond the thesis's TD(0); docs/learner.md) (default: the domain's; 0: none).
    actor : the actor's step: ``"gradient"`` (eq. 2.13, theta += alpha_theta phi(s)
        phi(s)^T w, the thesis's; unset) or ``"natural"`` (theta += alpha_theta w on the
        active features, alpha_theta divided by their number as every step size is: the
        natural policy gradient, Silver et al. 2014 §4.3; with compatible features the
        Fisher metric's inverse turns phi phi^T w into w, so the step does not shrink with
        the features' scale).  On the one-hot grid the two are the same step
        (docs/learner.md, "The natural actor step and a decaying step size").
    actor_decay : the actor's step size in cycle c (from 0) is alpha_theta / (1 + c /
        actor_decay), a Robbins-Monro schedule that lets the learners settle (unset:
        constant, the thesis's).
    box_low, box_high : the basis's box, one value per state dimension (default: the
        domain's state bounds; where they are infinite, from data: :func:`data_box`).
    """

    gamma: float | None = None
    alpha_theta: float | None = None
    alpha_w: float | None = None
    alpha_v: float | None = None
    sigma: float | None = None
    bins: tuple[int, ...] | None = None
    clamp_theta: bool = True
    basis: str | None = None
    tilings: int | None = None
    trace_decay: float | None = None
    shaping: str | None = None
    actor: str | None = field(default=None, metadata=IF_SET)
    actor_decay: float | None = field(default=None, metadata=IF_SET)
    box_low: tuple[float, ...] | None = field(default=None, metadata=IF_SET)
    box_high: tuple[float, ...] | None = field(default=None, metadata=IF_SET)

    constraints: ClassVar = {"gamma": Interval(0.0, 1.0), "alpha_theta": Interval(0.0),
                             "alpha_w": Interval(0.0), "alpha_v": Interval(0.0),
                             "sigma": Interval(0.0), "bins": Items(Interval(1), kind=int),
                             "basis": Choice(BASIS_KINDS),
                             "tilings": Interval(1), "trace_decay": Interval(0.0, 1.0),
                             "shaping": Choice(SHAPINGS),
                             "actor": Choice(ACTOR_STEPS),
                             "actor_decay": Interval(0.0, open_low=True),
                             "box_low": Items(kind=float), "box_high": Items(kind=float)}

    def resolve(self, env: ArmrlEnv, states: np.ndarray | None = None,
                where: str = "") -> dict[str, Any]:
        """Every setting, with the domain's defaults filled in; the basis's box where the
        domain's bounds are infinite from ``states`` (rows of states the run learns from,
        named ``where`` in messages), or without them from a probe of the task
        (:func:`data_box`)."""
        from armrl.rl.basis import BASES, SETTINGS, make_basis, settings_of

        defaults = dict(env.dpg_defaults())
        per_basis = defaults.pop("bases", {})
        basis = self.basis or defaults.get("basis", BASIS_DEFAULTS["basis"])
        own = settings_of(basis)
        out = {"basis": basis, **own, **BASIS_DEFAULTS, **defaults, **per_basis.get(basis, {})}
        out.update(basis=basis, gamma=defaults.get("gamma", env.gamma))  # (a domain may name
        # its learner's gamma)
        for key in ("gamma", "alpha_theta", "alpha_w", "alpha_v", "sigma", "bins", *SETTINGS,
                    "trace_decay", "actor", "actor_decay"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if len(out["bins"]) != len(env.state_names):
            raise ParameterError(f"bins: need one entry per state dimension "
                                 f"{env.state_names}, got {list(out['bins'])}")
        out["bins"] = tuple(int(b) for b in out["bins"])
        out["clamp_theta"] = self.clamp_theta
        shaping = self._shaping(env, out.pop("shaping", None))
        if shaping is not None:
            out["shaping"] = shaping
        if basis == "group_tiles":  # the domain's groups of dimensions (each alone: none)
            out["basis_groups"] = tuple(env.state_groups or ())
            out["basis_action_groups"] = tuple(env.action_groups or ())
        for key in SETTINGS:
            if key in own:
                out[key] = type(own[key])(out[key])
            elif getattr(self, key) is not None:  # asked for, it would be silently dropped
                kinds = [kind for kind in BASES if key in settings_of(kind)]
                has = "basis has" if len(kinds) == 1 else "bases have"
                raise ParameterError(f"{key}: only the {' and '.join(kinds)} {has} {key} "
                                     f"(basis {basis!r}); leave {key} out or use basis "
                                     f"{kinds[0]}")
            else:
                out.pop(key, None)
        out.update(self._box(env, out, states, where))
        make_basis(out)  # a bad basis fails here, before any learning
        return out

    def _shaping(self, env: ArmrlEnv, default: str | None) -> str | None:
        """``"potential"`` where the learner's reward is shaped (the option, else the
        domain's default), else None: the settings of a run without shaping hold no
        ``shaping`` (they are those recorded before it existed)."""
        import numpy as np

        shaping = self.shaping or default or "none"
        if shaping == "none":
            return None
        if env.potential(np.zeros((1, len(env.state_names)))) is None:
            raise ParameterError(f"shaping: {env.name} declares no potential to shape "
                                 "its reward with; use shaping 'none'")
        return shaping

    def _box(self, env: ArmrlEnv, cfg: dict[str, Any], states: np.ndarray | None,
             where: str) -> dict[str, Any]:
        """``basis_low`` / ``basis_high``: the options, else the domain's, with infinite
        entries from data (then also ``box_from``, which records where they came from)."""
        import numpy as np

        if (self.box_low is None) != (self.box_high is None):
            raise ParameterError("box_low, box_high: give both or neither")
        d = len(env.state_names)
        if self.box_low is not None:
            low, high = np.asarray(self.box_low, float), np.asarray(self.box_high, float)
            if len(low) != d or len(high) != d or not (
                    np.isfinite(low).all() and np.isfinite(high).all() and np.all(low < high)):
                raise ParameterError(f"box_low, box_high: need {d} finite values each (one per "
                                     f"state {', '.join(env.state_names)}), each low < high; "
                                     f"got {list(low)} / {list(high)}")
            return {"basis_low": tuple(low.tolist()), "basis_high": tuple(high.tolist()),
                    "box_from": "option"}
        low, high = np.array(cfg["basis_low"], float), np.array(cfg["basis_high"], float)
        open_ = ~(np.isfinite(low) & np.isfinite(high))
        if not open_.any():
            return {}
        origin = where or "a probe of random-action episodes"
        q_low, q_high = data_box(env, states, origin)
        low[open_], high[open_] = q_low[open_], q_high[open_]
        return {"basis_low": tuple(low.tolist()), "basis_high": tuple(high.tolist()),
                "box_from": f"{BOX_QUANTILES[0]:g}-{BOX_QUANTILES[1]:g} quantiles of "
                            f"{'the samples' if where else 'a probe'}"}


@dataclass(frozen=True)
class LearnParams(DPGParams):
    """``learn``: COPDAC-Q settings plus the experiment's shape.

    The ``learn`` stage's one parameter set: the transfer settings (``w_input`` to
    ``world_reward``) are read by :func:`armrl.transfer.learn_with_transfer` only; the
    plain learner ignores them.

    Attributes
    ----------
    learners : independent learners run in lockstep.
    cycles : learning episodes per learner.
    eval_episodes : evaluation episodes per learner after each learning episode.
    start : where the learning and evaluation episodes start, a word of
        :data:`armrl.envs.STARTS`: ``"eval"`` (the domain's evaluation starts),
        ``"zero"`` (the all-zero state, the arm's real-data start) or ``"sampling"``.
    w_input, w_decay : the biasing rate of eq. 6.3, when learning is biased toward a
        policy (docs/design.md §11.2's defaults: 0.003 / 0.001 with the critic biased
        too; configs/thesis use 0.01 / 0.001; the thesis's 0.001 / 0.001 is too weak).
    final_episodes : each learner's best and final policies are evaluated again on
        this many episodes to choose the one kept as "best": the best of a few
        evaluation episodes per cycle is mostly luck.
    schedule : with a model library: when each learner runs match / FQI / bias
        (``"pow2"``: at learning steps 1, 2, 4, 8, ... as §7.2; ``"every:N"``).
    fqi_n_init, fqi_n_fqi : the FQI run on a matched model world (Alg. 5.3 / 5.4; 20 init
        iterations solved a matched arm world to -298, 100 to -164: docs/design.md §11.3).
    bias_critic : also bias the critic (w, v) toward the critic kept with the biasing
        policy, when it is on the learners' basis (beyond the thesis; on by default: a
        learner pulled toward a good theta forgets it while its own critic is still
        zero).
    world_reward : with a model library, what labels the matched world's samples for
        FQI: ``"model"`` (the matched reward model, Alg. 6.3) or ``"own"`` (the reward
        this learner learns on; beyond the thesis, docs/design.md §11.4).
    theta_m : with a model library, what a match is biased toward: ``"fqi"`` (Alg. 6.1
        steps 9-10: continuous FQI on the matched model world, linearised) or
        ``"stored"`` (beyond the thesis: the matched source's kept policy on the
        learners' basis, as §6.4's fixed-reward shortcut does; FQI where none was kept).
    evidence : with a model library, which evidence decides the candidate sources
        (docs/design.md §10.8): ``"demonstrations"`` (beyond the thesis: where the new
        task's demonstrations end, given as the ``expert`` input, and where the
        learner's episodes terminate, on each source's demonstration model, judge the
        goal, and the transition list the dynamics; the reward list only chooses the
        reward model), ``"all"`` (the same, and the reward list's rejection vetoes
        too) or ``"models"`` (the transition and reward lists alone, Alg. 6.3).
    actor_warmup : each learner's first that many learning steps update only its critic
        (beyond the thesis; meant for learners biased toward a policy, whose cold
        critic's first gradients pull them off it; docs/design.md §11.4).  0: none.

    Fig. 6.1 (``bench/fig6_1.py --seed 1``: fresh seeds, 120 learners per condition, two
    source sets; gain over no biasing in mean return over cycles 1-100), near source
    set 0 / set 1: defaults -4.2% / +31.5%, ``bias_critic`` +12.7% / +41.3%,
    ``actor_warmup=3000`` +7.4% / +39.0%, both +22.1% / +43.4%; both were also the best
    for the medium and far sources over cycles 1-100, and far sources' last 20 cycles
    stay within 10% of no biasing with each (pooled -0.6% / +1.3% / -0.3% / +2.3%).  The
    head start still fades: a warmed critic does not stop the drift off a good policy
    once lambda has decayed.

    Ch. 7 on the default basis (3 manifest seeds, 20 library learners against 20 paired
    plain ones, mean over seeds of cycles 1-100 / last 20; docs/design.md §11.4):
    Fig. 7.1 plain -176.1 / -108.8; ``theta_m="fqi"`` -172.0 / -99.7; ``"stored"``
    -112.4 / -70.8; ``"stored"`` with ``bias_critic`` -132.9 / -63.3.  Fig. 7.4 plain
    -279.9 / -84.8; ``"fqi"`` -235.8 / -84.3; ``"stored"`` -445.4 / -82.0 (the cold
    critic drags the learners off the stored policy); ``"stored"`` with ``bias_critic``
    -110.6 / -78.7.  Hence the defaults ``theta_m="stored"``, ``bias_critic=True``.
    """

    learners: int = 20
    cycles: int = 500
    eval_episodes: int = 10
    start: str = "eval"
    w_input: float = 0.003
    w_decay: float = 0.001
    final_episodes: int = 100
    schedule: str = "pow2"
    fqi_n_init: int = 100
    fqi_n_fqi: int = 5
    bias_critic: bool = True
    world_reward: str = "model"
    theta_m: str = "stored"
    evidence: str = "demonstrations"
    actor_warmup: int = 0

    constraints: ClassVar = {**DPGParams.constraints, "learners": Interval(1),
                             "cycles": Interval(1), "eval_episodes": Interval(1),
                             "start": Choice(STARTS),
                             "w_input": Interval(0.0, 1.0), "w_decay": Interval(0.0),
                             "final_episodes": Interval(1), "fqi_n_init": Interval(0),
                             "schedule": Pattern(r"pow2|every:[1-9][0-9]*", "pow2 or every:N"),
                             "fqi_n_fqi": Interval(0), "actor_warmup": Interval(0),
                             "world_reward": Choice(("model", "own")),
                             "theta_m": Choice(("fqi", "stored")),
                             "evidence": Choice(("demonstrations", "all", "models"))}


@dataclass(frozen=True)
class FQIParams:
    """Parameters of continuous FQI.

    Attributes
    ----------
    gamma : discount (default: the domain's).
    n_init : iterations of Alg. 5.3 (state-only trees: the sampling policy's Q).
    n_fqi : Q-MAX backups of Alg. 5.4.
    max_depth : depth limit of every Q-tree (the thesis's 30, effectively unlimited).
    min_leaf : smallest leaf of the Q-trees (default: 5 for one tree, 1 for an ensemble).
        One tree: 1 overfits, and 3 or 10 were no better than 5 over 5 sample sets of
        Tables 5.1 row 0 and 5.2.  An ensemble grows fully (Geurts et al. 2006's n_min = 2
        for regression: averaging removes the variance; Table 5.1 row 0, pi_tree /
        pi_tabular -33 / -38 with leaf 1 vs -64 / -108 with leaf 5 on the same samples).
        docs/fqi.md, docs/design.md §9.4.
    ensemble : 1 = one best-split tree (the thesis); N > 1 = N averaged extra-trees
        (binary random splits).
    split : the single tree's splits.  Default ``"binary"``, not the thesis's
        ``"ternary"``: an expert's tabular policy repeats exact action values, a ternary
        "=" split on the action isolates one of them as a point box, and Q-MAX then offers
        that single action to every state below the node (Table 5.1 row 0, 5 sample sets:
        pi_tabular -405 ternary vs -120 binary, random -413; docs/fqi.md).
    rule : pi_tree's action in its best interval.  Default ``"data"``: the mean action of
        the training samples in the best leaf (inside the interval, which the tree values
        alike; an action the data support).  ``"midpoint"`` / ``"uniform"`` are the
        thesis's: where no action split is reachable the midpoint is the action space's
        centre (0), which Alg. 6.5's per-cell means then dilute (Table 5.2 over 5 sets:
        pi_tabular 200 / 170 / 184 with ``"data"`` vs 178 / 132 / 91 with ``"midpoint"``
        for masses 0.1 / 1.0 / 2.0).  An ensemble uses the midpoint of its best cell.
    tol_changed : stop early when at most this share of the samples' next states changed
        their greedy action (moved by more than 1% of the action range,
        :data:`armrl.rl.fqi.CHANGED`) ...
    tol_residual : ... and the RMS Bellman residual is at most this.
    basis : the state basis of pi_linear, ``tabular``, ``tiles`` or ``linear`` (default:
        the domain's learner basis, so that a learner reads pi_linear on its own basis).
    tilings : the number of offset tilings of a tiles basis (default: the domain's).
    bins : bins per state dimension of pi_linear's basis (default: the domain's).
    n_jobs : threads fitting an ensemble's trees and sharing the rows of its predictions
        and Q-MAX (default: the cores this process may use).  The same result for any
        value, so it is never recorded (no stage key or artifact depends on it).
    split_search : how the single tree finds its splits: ``"exact"`` (default: every
        threshold between two sample values) or ``"hist"`` (at most 255 global quantile
        edges per feature, compiled, :mod:`armrl.trees.hist`; docs/fqi.md).
    box_low, box_high : pi_linear's basis box, one value per state dimension (default:
        the domain's state bounds; where they are infinite, the samples' quantiles).
    """

    gamma: float | None = None
    n_init: int = 100
    n_fqi: int = 5
    max_depth: int = 30
    min_leaf: int | None = None
    ensemble: int = 1
    split: str = "binary"
    rule: str = "data"
    tol_changed: float = 0.0
    tol_residual: float = 0.0
    basis: str | None = None
    tilings: int | None = None
    bins: tuple[int, ...] | None = None
    n_jobs: int | None = field(default=None, metadata=RUNTIME)
    split_search: str | None = field(default=None, metadata=IF_SET)
    box_low: tuple[float, ...] | None = field(default=None, metadata=IF_SET)
    box_high: tuple[float, ...] | None = field(default=None, metadata=IF_SET)

    @property
    def leaf_size(self) -> int:
        """The Q-trees' smallest leaf (``min_leaf`` or its default for the model kind)."""
        if self.min_leaf is not None:
            return self.min_leaf
        return 5 if self.ensemble == 1 else 1

    constraints: ClassVar = {
        "gamma": Interval(0.0, 1.0), "n_init": Interval(0), "n_fqi": Interval(0),
        "max_depth": Interval(1), "min_leaf": Interval(1), "ensemble": Interval(1),
        "split": Choice(("binary", "ternary")), "rule": Choice(("data", "midpoint", "uniform")),
        "tol_changed": Interval(0.0, 1.0), "tol_residual": Interval(0.0), "n_jobs": Interval(1),
        "basis": Choice(BASIS_KINDS), "tilings": Interval(1),
        "split_search": Choice(("exact", "hist")),
        "box_low": Items(kind=float), "box_high": Items(kind=float)}

    def linear_settings(self, env: ArmrlEnv, states: np.ndarray, where: str) -> dict[str, Any]:
        """pi_linear's basis settings: the domain's learner basis with this run's overrides
        (where the domain's bounds are infinite, a box from ``states``, the samples)."""
        from armrl.rl.basis import SETTINGS

        overrides = {key: getattr(self, key) for key in (*SETTINGS, "box_low", "box_high")}
        return DPGParams(basis=self.basis, bins=self.bins, **overrides).resolve(
            env, states, where)


BOX_QUANTILES = (0.01, 0.99)
"""A box from data spans these quantiles of each state dimension (outliers of random
dynamics, e.g. a joint velocity's spikes, would stretch a min / max box)."""
PROBE_EPISODES = 20
PROBE_SEED = 0
"""The probe's fixed seed: the box is a function of the task alone, the same in every
stage and run that learns on it."""


def data_box(env: ArmrlEnv, states: np.ndarray | None, where: str
             ) -> tuple[np.ndarray, np.ndarray]:
    """Per state dimension, the :data:`BOX_QUANTILES` of ``states``, or (None) of the
    states of :data:`PROBE_EPISODES` random-action episodes from the task's evaluation
    starts; a ParameterError naming ``where`` and the dimension where it is constant."""
    import numpy as np

    if states is None:
        key = (env.name, tuple(sorted((k, repr(v)) for k, v in env.params.items())))
        if key not in _PROBES:
            _PROBES[key] = _probe_states(env)
        states = _PROBES[key]
    low, high = np.quantile(np.asarray(states, float), BOX_QUANTILES, axis=0)
    flat_dims = np.flatnonzero(~(high > low))
    if flat_dims.size:
        j = int(flat_dims[0])
        raise ParameterError(f"{where}: state {env.state_names[j]} is constant over the data "
                             f"({low[j]:g}), so the basis's box cannot come from it; give "
                             "--box-low and --box-high")
    return low, high


_PROBES: dict[tuple, np.ndarray] = {}  # task -> its probe's states (one probe per process)


def _probe_states(env: ArmrlEnv) -> np.ndarray:
    """The states of :data:`PROBE_EPISODES` uniform-random-action episodes from the task's
    evaluation starts (seed :data:`PROBE_SEED`)."""
    import numpy as np

    from armrl.rl.rollout import run_episodes

    rng = np.random.default_rng(PROBE_SEED)
    act = env.action_space

    def uniform(s: np.ndarray) -> np.ndarray:
        return rng.uniform(act.low, act.high, (len(s), len(act.low)))

    flat = run_episodes(env, uniform, PROBE_EPISODES, rng, start="eval").flat()
    return np.concatenate([flat["s"], flat["s2"]])
