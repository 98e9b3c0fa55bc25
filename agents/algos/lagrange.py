"""The Lagrange multiplier of cost-constrained policy optimisation, and its update rules.

The constrained problem: maximise the expected return J_R(pi) subject to J_C(pi) <= d,
with J_C the expected undiscounted cost per episode and d = ``cost_limit`` [cost per
episode] (with ``info["cost"]`` in {0, 1}: at most d unsafe steps per episode). Its
Lagrangian relaxation is max_pi min_{lambda >= 0} J_R - lambda (J_C - d): the policy step
(``PPOLagrangian``) uses the current lambda; the multiplier step here uses J_C,k, the mean
cost of the episodes that finished in rollout k, once per rollout. Every update projects
lambda onto lambda >= 0. With Delta_k = J_C,k - d:

``update: plain`` (default; OmniSafe's ``Lagrange``, projected gradient ascent on the
Lagrangian, here with plain SGD where OmniSafe defaults to Adam)::

    lambda_k = max(0, lambda_{k-1} + lr * Delta_k),        lambda_0 = init

``update: pid`` (Stooke, Achiam & Abbeel, "Responsive Safety in Reinforcement Learning by
PID Lagrangian Methods", ICML 2020, Algorithm 2)::

    I_k      = max(0, I_{k-1} + ki * Delta_k)              I_0 = init   (integral, clipped >= 0)
    D_k      = max(0, J_C,k - J_C,k-1)                     J_C,0 = 0    (derivative on the rise only)
    lambda_k = max(0, kp * Delta_k + I_k + kd * D_k)       lambda_0 = init

This is Algorithm 2 with its integral kept in multiplier units (I_k = ki * I_paper, so
``init`` starts it, as in OmniSafe's ``PIDLagrangian``), without OmniSafe's EMA smoothing of
Delta and J_C and without its derivative delay (the paper's plain form). With kp = kd = 0
it is the plain update with lr = ki.

Units: costs count unsafe steps, so lambda [-] weighs one unit of cost advantage against
the standardised reward advantage; ``lr``, ``kp``, ``ki``, ``kd`` are [1/cost] (lambda per
unit of episode cost). No torch here: a config can validate ``lagrangian`` against
:data:`LAGRANGIAN_SCHEMA` without importing the learner.
"""

from __future__ import annotations

import math

from tracked_env.config import ConfigError, Key, validate

UPDATES = ("plain", "pid")

LAGRANGIAN_SCHEMA = {
    "update": Key(str, default="plain", choices=UPDATES),
    "lr": Key(float, "1/cost", "[0, 1000]", default=0.035),
    "kp": Key(float, "1/cost", "[0, 1000]", default=0.1),
    "ki": Key(float, "1/cost", "[0, 1000]", default=0.01),
    "kd": Key(float, "1/cost", "[0, 1000]", default=0.01),
    "init": Key(float, "-", "[0, 1e6]", default=0.0),
}
"""The ``lagrangian`` options. ``lr`` is the plain update's step, ``kp``/``ki``/``kd`` the
PID gains; each rule ignores the other's keys. Defaults: OmniSafe's PPOLag ``lambda_lr``
(0.035) and CPPOPID gains (0.1, 0.01, 0.01)."""

COST_LIMIT = Key(float, "cost per episode", "[0, 1e9]")
"""``cost_limit`` d: the budget of expected undiscounted cost per episode."""


class LagrangeMultiplier:
    """lambda >= 0 and the controller state behind it; :meth:`update` once per rollout.

    Args:
        cost_limit: d [cost per episode], in [0, 1e9].
        lagrangian: a mapping of :data:`LAGRANGIAN_SCHEMA` options (missing keys take
            their defaults), or None for all defaults.

    Raises ConfigError (a ValueError) naming the parameter, its unit and range.

    Attributes:
        value: the current multiplier lambda [-].
        integral: the PID integral I_k [-] (unused by the plain rule).
        previous_cost: J_C of the last update [cost per episode] (PID derivative).
        n_updates: updates done.
    """

    def __init__(self, cost_limit: float, lagrangian: dict | None = None):
        try:
            self.cost_limit = COST_LIMIT.check("cost_limit", cost_limit)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        self.options = validate({} if lagrangian is None else lagrangian, LAGRANGIAN_SCHEMA, "lagrangian")
        self.value = self.options["init"]
        self.integral = self.options["init"]
        self.previous_cost = 0.0
        self.n_updates = 0

    def update(self, episode_cost: float) -> float:
        """Step lambda with the mean episode cost J_C [cost per episode] of a rollout;
        return the new lambda. ValueError for a NaN or infinite cost."""
        if not math.isfinite(episode_cost):
            raise ValueError(f"episode_cost [cost per episode] must be finite, got {episode_cost!r}")
        opt = self.options
        delta = episode_cost - self.cost_limit
        if opt["update"] == "plain":
            self.value = max(0.0, self.value + opt["lr"] * delta)
        else:
            self.integral = max(0.0, self.integral + opt["ki"] * delta)
            rise = max(0.0, episode_cost - self.previous_cost)
            self.value = max(0.0, opt["kp"] * delta + self.integral + opt["kd"] * rise)
        self.previous_cost = float(episode_cost)
        self.n_updates += 1
        return self.value

    def __repr__(self) -> str:
        return (
            f"LagrangeMultiplier(cost_limit={self.cost_limit}, options={self.options}, "
            f"value={self.value}, integral={self.integral}, previous_cost={self.previous_cost})"
        )
