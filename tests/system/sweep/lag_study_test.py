#!/usr/bin/env python3
"""The policy-lag study's table (experiments/report/lag_study.py) on synthetic
run directories whose values are known: paired changes, unfinished runs left
out, and the interval verdicts."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', '..', 'experiments', 'report'))
import lag_study  # noqa: E402

EPISODES, EXPLORE = 20, 300


def write_run(root, lag, scheme, seed, utilities, exit_code=0):
    d = os.path.join(root, 'lag%d' % lag, scheme, 'seed%d' % seed)
    os.makedirs(os.path.join(d, 'metrics'))
    with open(os.path.join(d, 'run.yaml'), 'w') as f:
        f.write('exit_code: %d\n' % exit_code)
    with open(os.path.join(d, 'metrics', 'episodes_actor0.csv'), 'w') as f:
        f.write('episode,mean_sum_utility\n')
        for i, u in enumerate(utilities):
            f.write('%d,%r\n' % (i, u))


def write_plan(root, lag):
    with open(os.path.join(root, 'lag%d.plan.yaml' % lag), 'w') as f:
        f.write('profiles:\n  quick:\n    episodes: %d\n    overrides: {learning.exploration_states: %d}\n'
                % (EPISODES, EXPLORE))


class LagStudy(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.root = self.tmp.name
        for lag in (0, 1):
            write_plan(self.root, lag)
        # Seeds differ by a factor of 100; lag 1 doubles every seed's values: +100 % exactly.
        for seed, scale in ((1, 1.0), (2, 100.0), (3, 10.0)):
            base = [scale * (1 + i) for i in range(EPISODES)]
            write_run(self.root, 0, 'A', seed, base)
            write_run(self.root, 1, 'A', seed, [2 * u for u in base])
            # B: lag 1 equal to lag 0 but for seed-dependent noise of either sign.
            write_run(self.root, 0, 'B', seed, base)
            write_run(self.root, 1, 'B', seed, [u * (1 + 0.01 * (seed - 2)) for u in base])
        write_run(self.root, 1, 'A', 4, [1.0] * EPISODES, exit_code=130)   # interrupted: left out
        write_run(self.root, 1, 'B', 4, [1.0] * (EPISODES - 1))            # short: left out

    def tearDown(self):
        self.tmp.cleanup()

    def test_values_and_left_out_runs(self):
        data, schemes, episodes, explore = lag_study.load(self.root, ['0', '1'])
        self.assertEqual((episodes, explore), (EPISODES, EXPLORE))
        self.assertEqual(sorted(schemes), ['A', 'B'])
        self.assertEqual(sorted(data[('A', '1')]), ['seed1', 'seed2', 'seed3'])
        self.assertEqual(sorted(data[('B', '1')]), ['seed1', 'seed2', 'seed3'])
        final, curve, conv = data[('A', '0')]['seed1']
        self.assertAlmostEqual(final, sum(range(11, 21)) / 10.0)        # the last 10 episodes of 1..20
        self.assertAlmostEqual(curve, sum(range(4, 21)) / 17.0)         # from episode 3 (300 states) on

    def test_paired_change(self):
        data, _, _, _ = lag_study.load(self.root, ['0', '1'])
        a = lag_study.paired(data[('A', '0')], data[('A', '1')], 0, True)
        self.assertTrue(a.startswith('+100.0% ± 0.0%'), a)
        self.assertIn('excludes 0', a)
        b = lag_study.paired(data[('B', '0')], data[('B', '1')], 0, True)
        self.assertTrue(b.startswith('+0.0%'), b)
        self.assertIn('holds 0', b)
        self.assertEqual(lag_study.paired(data[('A', '0')], {}, 0, True), '')


if __name__ == '__main__':
    unittest.main()
