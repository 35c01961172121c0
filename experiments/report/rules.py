"""The statistical rules of the learning report (Figs. 7-10, overhead, claims).

Standard library only, so that the rules can be tested without the runs:
tests/system/sweep/report_rules_test.py.
"""
import math

# Two-sided Student-t 97.5% quantiles by degrees of freedom (index 0 unused).
T975 = [0, 12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042]

WINDOW = 10            # a run's final value: mean of its last WINDOW episodes; moving-average width
TOL = 0.05             # convergence: the moving average within 5% of the settled value
SETTLED_FRACTION = 0.1 # the settled value: mean of the last 10% of the episodes (at least WINDOW)
POOR_ENERGY_FACTOR = 2.0  # a run in a poor optimum: final energy above twice the median of its seed's runs


def est(xs):
    """(mean, half-width of the Student-t 95% CI, n) of the finite values of xs."""
    xs = [x for x in xs if x is not None and not math.isnan(x)]
    n = len(xs)
    if n == 0:
        return (float('nan'), float('nan'), 0)
    m = sum(xs) / n
    if n == 1:
        return (m, 0.0, 1)
    s = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1))
    return (m, T975[min(n - 1, 30)] * s / math.sqrt(n), n)


def final_value(u, window=WINDOW):
    """Mean of the last `window` episodes (all of them in a shorter run)."""
    w = min(window, len(u))
    return sum(u[-w:]) / w if w else float('nan')


def settled_value(u, window=WINDOW, settled_fraction=SETTLED_FRACTION, settled_episodes=None):
    """Mean of the last settled_fraction of the episodes (at least `window`, at most all);
    settled_episodes fixes the count instead."""
    n = len(u)
    k = settled_episodes if settled_episodes is not None else max(window, int(round(settled_fraction * n)))
    k = min(max(k, 1), n)
    return sum(u[-k:]) / k


def convergence_episode(u, window=WINDOW, tol=TOL, settled_fraction=SETTLED_FRACTION, settled_episodes=None):
    """The first episode (1-based) from which the `window`-episode moving average of u
    stays within tol of the settled value, the mean of the last settled_fraction of the
    episodes (at least `window`; settled_episodes fixes the count instead).

    A run that never settles converges at its last episode; None if it is shorter
    than the window. A settled value averaged over many episodes keeps the rule from
    measuring the environment's own noise: with the last `window` episodes as the
    reference, a policy that does not learn at all "converged" hundreds of episodes in.
    """
    n = len(u)
    if n < window:
        return None
    settled = settled_value(u, window, settled_fraction, settled_episodes)
    ma = [sum(u[i - window + 1:i + 1]) / window for i in range(window - 1, n)]
    conv = n
    for j in range(len(ma) - 1, -1, -1):
        if abs(ma[j] - settled) <= tol * abs(settled):
            conv = j + window
        else:
            break
    return conv


def verdict(e, paper, rel_tol=0.25):
    """How a measured (mean, ci, n) stands against the paper's value."""
    m, c, n = e
    if n == 0 or math.isnan(m):
        return 'not measured'
    if n > 1 and abs(m - paper) <= c:
        if abs(m) <= c:
            return 'not resolved (the CI holds both 0 and the paper value)'
        return 'holds (paper value inside the CI)'
    same = (m > 0) == (paper > 0)
    if n > 1 and abs(m) <= c:
        return 'does not hold (no difference resolved)'
    if not same:
        return 'does not hold (opposite sign)'
    if abs(m - paper) <= rel_tol * abs(paper):
        return 'holds (within 25% of the paper value)' if n == 1 else 'holds in direction; size within 25%'
    return 'direction only (size differs)'


def poor_runs(energy_by_run, seed_of, factor=POOR_ENERGY_FACTOR):
    """The runs whose final energy exceeds `factor` times the median final energy of
    the runs with the same seed (the same UE placement and draws).

    energy_by_run: {run key: final energy}; seed_of: run key -> seed. Returns
    {run key: its energy over that median} for the flagged runs.
    """
    by_seed = {}
    for k, e in energy_by_run.items():
        by_seed.setdefault(seed_of(k), []).append(e)
    med = {}
    for s, es in by_seed.items():
        es = sorted(es)
        n = len(es)
        med[s] = es[n // 2] if n % 2 else 0.5 * (es[n // 2 - 1] + es[n // 2])
    return {k: e / med[seed_of(k)] for k, e in energy_by_run.items() if e > factor * med[seed_of(k)]}


def relapse_fraction(u, start=50, window=WINDOW, level=0.8, settled_fraction=SETTLED_FRACTION):
    """Of the non-overlapping `window`-episode blocks from episode `start` on, the
    fraction whose mean utility is below `level` times the settled value (the mean
    of the last settled_fraction of the episodes, at least `window`): how often a
    trained policy falls back. None when no block fits."""
    n = len(u)
    if n == 0 or start + window > n:
        return None
    settled = settled_value(u, window, settled_fraction)
    blocks = [sum(u[i:i + window]) / window for i in range(start, n - window + 1, window)]
    return sum(1 for b in blocks if b < level * settled) / len(blocks)
