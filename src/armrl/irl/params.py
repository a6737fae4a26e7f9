"""The ``irl`` stage's parameters, declared apart from the code that runs them (the command
builds its options without importing the tree engine; docs/design.md §14, "Start-up")."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from armrl.params import IF_SET, Choice, Interval, validate_fields

ABSORBING = ("zero", "worst", "best")
"""``absorbing``'s words (:data:`armrl.rl.reward.ABSORBING`: a test checks they agree)."""

IRL_ALGORITHMS = ("d-csirl", "t-csirl", "ct-csirl")
"""The CSIRL variants, the keys of :data:`armrl.irl.algorithms.IRL` (a test checks they
agree)."""


@dataclass(frozen=True)
class IRLParams:
    """Parameters of ``irl``.

    Attributes
    ----------
    algorithm : the CSIRL variant, ``"d-csirl"``, ``"t-csirl"`` or ``"ct-csirl"``.
    gamma : discount of the inverse Bellman step (default: the domain's).
    max_depth : depth limit of the score and reward trees (the thesis's 20).
    min_samples_leaf : smallest leaf of the score and reward trees (both, when set;
        unset, 50 except 5 for T-CSIRL's score tree).  Evidence, CT-CSIRL
        (three arm tasks): with 5 its linear-Gaussian score tree overfits (held-out
        log-likelihood -22.3 / -12.8 / -18.0 vs -3.6 / -3.2 / -5.1 with 50) and learners
        on the rewards scored -166 / -270 / -354 vs -97 / -180 / -156 over the last 50
        of 200 cycles.  T-CSIRL (discrete cart-pole, masses 0.1 / 1.0 / 2.0 x 5 seeds,
        Fig. 4.1 data): a reward tree with leaves of 5 samples fits four linear
        coefficients to five points and extrapolates wildly (held-out RMSE on r_hat 1.62,
        up to 6.2; |reward| up to 89 beside an r_hat range of [-1.9, 1]) where 50 gives
        0.18 (at most 0.23; |reward| at most 2.5), and learners on the rewards scored
        155 / 175 / 187 vs 178 / 182 / 186 (last 5 of 20 cycles, seeds 0-4; fresh seeds
        5-9: 173 / 140 / 148 vs 183 / 147 / 174); the classification score tree is best
        held out with 5 (log-likelihood -0.009 vs -0.025 with 50, probabilities floored
        at 1e-3).
    features : D-CSIRL only: ``"raw"`` states (the thesis's baseline) or the
        one-hot ``"tabular"`` basis of the domain's learners.
    preference : the heuristic expert preference of Alg. 4.2 (discrete
        actions only); default on for D- and T-CSIRL, off for CT-CSIRL.
    held_out : fraction of expert episodes held out to report the score's
        log-likelihood (the final score is then fitted on all of them).
    score_q : CT-CSIRL's Q read off its score tree: ``"probability"`` (default: the thesis's
        eq. 4.6, Q = f_CDF(a; mu(s), sigma)) or ``"density"`` (the leaf's Gaussian log
        density, sigma floored at delta, the mean clipped to the action bounds):
        docs/irl.md, "The score's Q".
    r_hat : the reward the reward model is fitted to: ``"bellman"`` (default: the
        thesis's inverse Bellman step, Alg. 4.1 step 3, r_hat = Q(s, a) - gamma Q(s',
        pi_C(s'))) or ``"agreement"`` (r_hat = Q(s, a) - Q(s, pi_C(s)): the same minus
        its potential-based shaping term, so the same optimal policies): docs/irl.md,
        "The inverse Bellman step's shaping term".
    reward_model : CT-CSIRL's reward: ``"tree"`` (default: the thesis's reward tree,
        linear leaves regressed on r_hat over the expert and random transitions) or
        ``"score"`` (the agreement Q(s, a) - Q(s, pi_C(s)) read off the score tree
        itself, no regression; ``r_hat`` does not apply): docs/irl.md.
    absorbing : what the state after a termination is worth to the learners of the
        reward: ``"zero"`` (the thesis's: the reward as fitted, the learners' value 0
        after an end), ``"worst"`` (the reward mapped onto [0, 1] by its range over the
        fitted transitions: an end is worth the least a step gives) or ``"best"`` (onto
        [-1, 0]: the most); unset: the domain's (a MuJoCo task's ``"worst"``), else
        ``"worst"`` where the task declares a success that a termination is not (the
        cart-pole's: its terminations are falls), else ``"zero"``
        (:class:`armrl.rl.reward.AbsorbingReward`; docs/irl.md, "The episode's end").
    screen : CT-CSIRL's linear-Gaussian score tree: eq. 4.9 is evaluated on this many
        candidate splits per node and feature, those the Gram statistics rank first
        (default: the tree engine's, 64); 0: on every candidate, the thesis's search
        (docs/design.md §6.2).
    """

    algorithm: str = "ct-csirl"
    gamma: float | None = None
    max_depth: int = 20
    min_samples_leaf: int | None = None
    features: str = "raw"
    preference: bool | None = None
    held_out: float = 0.2
    screen: int | None = field(default=None, metadata=IF_SET)
    score_q: str | None = field(default=None, metadata=IF_SET)
    r_hat: str | None = field(default=None, metadata=IF_SET)
    reward_model: str | None = field(default=None, metadata=IF_SET)
    absorbing: str | None = field(default=None, metadata=IF_SET)

    constraints: ClassVar = {
        "algorithm": Choice(IRL_ALGORITHMS), "gamma": Interval(0.0, 1.0),
        "max_depth": Interval(1), "min_samples_leaf": Interval(1),
        "features": Choice(("raw", "tabular")), "held_out": Interval(0.0, 0.5),
        "screen": Interval(0), "score_q": Choice(("probability", "density")),
        "r_hat": Choice(("bellman", "agreement")), "reward_model": Choice(("tree", "score")),
        "absorbing": Choice(ABSORBING)}

    def __post_init__(self) -> None:
        validate_fields(self, "IRLParams")

    def leaf(self, tree: str) -> int:
        """The smallest leaf size in force for the ``"score"`` or ``"reward"`` tree."""
        if self.min_samples_leaf is not None:
            return self.min_samples_leaf
        return 5 if (tree, self.algorithm) == ("score", "t-csirl") else 50
