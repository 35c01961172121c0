"""The policy-lag study's table (scripts/lag_study.sh): per scheme and
learning.policy_lag the final utility, the curve mean and the convergence
episode over the seeds, and each lag against the first, paired by seed.

    python3 experiments/report/lag_study.py RUNS "0 1" COMMAND COMMIT > results/policy_lag.md
"""
import csv
import glob
import os
import sys

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rules import est, final_value, convergence_episode  # noqa: E402


def load(runs, lags):
    """(scheme, lag) -> {seed: (final utility, curve mean, convergence episode)} of the finished runs,
    the schemes in plan order, the episodes and the exploration states of the plan."""
    data, schemes, episodes, explore = {}, [], 0, 0
    for lag in lags:
        path = os.path.join(runs, 'lag%s.plan.yaml' % lag)
        if not os.path.exists(path):
            continue  # not started yet
        plan = yaml.safe_load(open(path))
        quick = plan['profiles']['quick']
        episodes, explore = quick['episodes'], quick['overrides']['learning.exploration_states']
        for ry in sorted(glob.glob(os.path.join(runs, 'lag' + lag, '*', 'seed*', 'run.yaml'))):
            run = os.path.dirname(ry)
            if yaml.safe_load(open(ry)).get('exit_code') != 0:
                continue  # running, failed or interrupted
            with open(os.path.join(run, 'metrics', 'episodes_actor0.csv')) as f:
                u = [float(r['mean_sum_utility']) for r in csv.DictReader(f)]
            if len(u) < episodes:
                continue
            scheme, seed = os.path.basename(os.path.dirname(run)), os.path.basename(run)
            if scheme not in schemes:
                schemes.append(scheme)
            first = min(len(u) - 1, explore // 100)  # the first episode after the uniform exploration (100 states each)
            curve = u[first:]
            data.setdefault((scheme, lag), {})[seed] = (final_value(u), sum(curve) / len(curve), convergence_episode(u))
    return data, schemes, episodes, explore


def ci(xs, fmt='%.4g'):
    m, h, n = est(xs)
    return (fmt + ' ± %.2g') % (m, h) if n else '-'


def paired(base, other, i, rel):
    """Over the seeds both have: other - base (rel: other / base - 1), mean and 95% half-width."""
    common = sorted(set(base) & set(other))
    if rel:
        xs = [other[k][i] / base[k][i] - 1.0 for k in common if base[k][i]]
    else:
        xs = [other[k][i] - base[k][i] for k in common]
    m, h, n = est(xs)
    if n < 2:
        return ''
    word = 'interval holds 0' if abs(m) <= h else '**interval excludes 0**'
    text = '%+.1f%% ± %.1f%%' % (100 * m, 100 * h) if rel else '%+.3g ± %.2g' % (m, h)
    return '%s (%s, %d seeds)' % (text, word, n)


def main():
    runs, lags, command, commit = sys.argv[1], sys.argv[2].split(), sys.argv[3], sys.argv[4]
    data, schemes, episodes, explore = load(runs, lags)
    print('## Policy lag and learning\n')
    print('`%s` on commit %s: Fig. 7\'s learned schemes on the calibrated scenario, quick profile (%d episodes, %d '
          'exploration states), each seed once per `learning.policy_lag`. Per run: the final utility (mean sum utility, '
          'bit/J, of the last 10 episodes), the curve mean (the mean over every episode after the uniform exploration: how '
          'fast it learns) and the convergence episode (the first from which the 10-episode moving average stays within '
          '5%% of the settled value; a run that never settles counts its last episode; experiments/report/rules.py). '
          'Mean ± 95%% half-width over the seeds. A seed fixes the UE positions, and utilities differ by orders of '
          'magnitude between seeds, so each lag is compared with lag %s paired by seed: the relative change of the final '
          'utility and of the curve mean, and the change of the convergence episode.\n'
          % (command, commit, episodes, explore, lags[0]))
    print('| scheme | policy_lag | seeds | final utility | curve mean | convergence episode | final vs lag %s '
          '| curve mean vs lag %s | convergence vs lag %s |' % ((lags[0],) * 3))
    print('|---|---|---|---|---|---|---|---|---|')
    for s in schemes:
        base = data.get((s, lags[0]), {})
        for lag in lags:
            d = data.get((s, lag), {})
            if not d:
                continue
            v = list(d.values())
            row = [s, lag, str(len(d)), ci([x[0] for x in v]), ci([x[1] for x in v]), ci([x[2] for x in v], '%.1f')]
            if lag == lags[0]:
                row += ['', '', '']
            else:
                row += [paired(base, d, 0, True), paired(base, d, 1, True), paired(base, d, 2, False)]
            print('| ' + ' | '.join(row) + ' |')


if __name__ == '__main__':
    main()
