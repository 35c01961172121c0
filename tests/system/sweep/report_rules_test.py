#!/usr/bin/env python3
"""The learning report's statistical rules (experiments/report/rules.py) against
hand-computed values and seeded synthetic learning curves."""
import math
import os
import random
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', '..', 'experiments', 'report'))
import rules  # noqa: E402


def noisy(levels, spread, seed):
    """One value per episode: levels[i] times a uniform factor in [1 - spread, 1 + spread]."""
    rng = random.Random(seed)
    return [v * (1.0 + rng.uniform(-spread, spread)) for v in levels]


class Estimate(unittest.TestCase):
    def test_student_t_interval(self):
        m, c, n = rules.est([1.0, 2.0, 3.0])
        self.assertEqual(n, 3)
        self.assertAlmostEqual(m, 2.0)
        self.assertAlmostEqual(c, 4.303 * 1.0 / math.sqrt(3.0), places=6)

    def test_one_value_and_none(self):
        self.assertEqual(rules.est([5.0]), (5.0, 0.0, 1))
        m, c, n = rules.est([None, float('nan')])
        self.assertEqual(n, 0)
        self.assertTrue(math.isnan(m))

    def test_final_value(self):
        self.assertAlmostEqual(rules.final_value(list(range(20))), sum(range(10, 20)) / 10.0)
        self.assertAlmostEqual(rules.final_value([1.0, 3.0]), 2.0)


class Convergence(unittest.TestCase):
    def test_a_policy_that_does_not_learn_converges_at_once(self):
        # 4% Gaussian episode noise, the Oracle's own spread in the paper profile's Fig. 7 runs.
        # The settled reference averages it out; a last-10 reference lets it through far more often.
        at_once = last10_at_once = 0
        for seed in range(100):
            rng = random.Random(seed)
            u = [1.0e7 * (1.0 + rng.gauss(0.0, 0.04)) for _ in range(600)]
            at_once += rules.convergence_episode(u) == rules.WINDOW
            last10_at_once += rules.convergence_episode(u, settled_episodes=rules.WINDOW) == rules.WINDOW
        self.assertGreaterEqual(at_once, 85)
        self.assertGreater(at_once, last10_at_once)

    def test_a_step_is_found(self):
        for seed in range(10):
            u = noisy([0.5] * 200 + [1.0] * 400, 0.02, seed)
            c = rules.convergence_episode(u)
            self.assertGreaterEqual(c, 201)
            self.assertLessEqual(c, 200 + rules.WINDOW)

    def test_a_relapse_delays_convergence(self):
        u = noisy([1.0] * 300 + [0.6] * 20 + [1.0] * 280, 0.02, 3)
        c = rules.convergence_episode(u)
        self.assertGreater(c, 320)
        self.assertLessEqual(c, 320 + rules.WINDOW)

    def test_a_ramp_converges_late(self):
        u = [float(i + 1) for i in range(100)]
        c = rules.convergence_episode(u)
        # settled = mean of the last 10 = 95.5; the moving average ending at episode e is e - 4.5
        self.assertEqual(c, min(e for e in range(10, 101) if abs((e - 4.5) - 95.5) <= 0.05 * 95.5))

    def test_short_runs(self):
        self.assertIsNone(rules.convergence_episode([1.0] * (rules.WINDOW - 1)))
        self.assertEqual(rules.convergence_episode([2.0] * rules.WINDOW), rules.WINDOW)

    def test_a_late_jump_is_not_convergence(self):
        # The last 10 episodes 10% up: a last-10 reference takes the new level as settled
        # and finds it five episodes after the jump; the settled reference (the last 60)
        # is off by more than 5% from the last moving average, so the run never settles.
        u = [1.0] * 590 + [1.1] * 10
        self.assertEqual(rules.convergence_episode(u, settled_episodes=rules.WINDOW), 595)
        self.assertEqual(rules.convergence_episode(u), 600)


class Verdict(unittest.TestCase):
    def test_cases(self):
        self.assertEqual(rules.verdict((0.0, 0.0, 0), 0.25), 'not measured')
        self.assertEqual(rules.verdict((0.24, 0.02, 5), 0.25), 'holds (paper value inside the CI)')
        self.assertTrue(rules.verdict((0.05, 0.3, 5), 0.25).startswith('not resolved'))
        self.assertTrue(rules.verdict((0.001, 0.002, 5), 0.25).startswith('does not hold (no difference'))
        self.assertTrue(rules.verdict((-0.1, 0.02, 5), 0.25).startswith('does not hold (opposite sign)'))
        self.assertEqual(rules.verdict((0.21, 0.01, 5), 0.25), 'holds in direction; size within 25%')
        self.assertEqual(rules.verdict((0.05, 0.01, 5), 0.25), 'direction only (size differs)')
        self.assertEqual(rules.verdict((0.22, 0.0, 1), 0.25), 'holds (within 25% of the paper value)')


class PoorRuns(unittest.TestCase):
    def test_flags_against_the_same_seed(self):
        e = {('a', 1): 0.012, ('b', 1): 0.011, ('c', 1): 0.046, ('a', 2): 0.030, ('b', 2): 0.031, ('c', 2): 0.029}
        flagged = rules.poor_runs(e, lambda k: k[1])
        self.assertEqual(sorted(flagged), [('c', 1)])
        self.assertAlmostEqual(flagged[('c', 1)], 0.046 / 0.012)

    def test_even_count_median(self):
        e = {1: 1.0, 2: 1.0, 3: 3.0, 4: 5.0}  # median 2.0: only 5.0 is above twice it
        self.assertEqual(sorted(rules.poor_runs(e, lambda k: 0)), [4])


class Relapses(unittest.TestCase):
    def test_fraction_of_low_blocks(self):
        u = [1.0] * 50 + [0.5] * 10 + [1.0] * 40   # blocks from episode 50: 0.5, 1, 1, 1, 1
        self.assertAlmostEqual(rules.relapse_fraction(u), 0.2)
        self.assertIsNone(rules.relapse_fraction([1.0] * 55))
        self.assertEqual(rules.relapse_fraction([1.0] * 100), 0.0)



class ClaimsSideBySide(unittest.TestCase):
    """experiments/report/claims.py: each scenario's rows in its own columns, a claim one scenario lacks 'not run'."""
    def test_two_scenarios(self):
        import json, subprocess, tempfile
        here = os.path.dirname(os.path.abspath(__file__))
        script = os.path.join(here, '..', '..', '..', 'experiments', 'report', 'claims.py')
        with tempfile.TemporaryDirectory() as d:
            os.makedirs(os.path.join(d, 'calibrated'))
            row = lambda c, m, v, r: {'claim': c, 'paper': 'P ' + c, 'measured': m, 'verdict': v, 'reason': r}
            json.dump({'scenario': 'literal', 'profile': 'paper', 'intro': 'lit intro', 'provenance': 'lit prov',
                       'rows': [row('A', '1%', 'holds', 'ra'), row('B', '2%', 'does not hold', 'rb')]},
                      open(os.path.join(d, 'claims.json'), 'w'))
            json.dump({'scenario': 'calibrated', 'profile': 'quick', 'intro': 'cal intro', 'provenance': 'cal prov',
                       'rows': [row('B', '20%', 'holds', 'rb2'), row('C', '3%', 'holds', 'rc')]},
                      open(os.path.join(d, 'calibrated', 'claims.json'), 'w'))
            subprocess.run([sys.executable, script, d], check=True, capture_output=True)
            md = open(os.path.join(d, 'claims.md')).read()
        self.assertIn('| claim | paper | literal: measured | literal: verdict | calibrated: measured | calibrated: verdict |', md)
        self.assertIn('| A | P A | 1% | holds | not run | - |', md)
        self.assertIn('| B | P B | 2% | does not hold | 20% | holds |', md)
        self.assertIn('| C | P C | not run | - | 3% | holds |', md)
        for text in ['lit intro', 'cal intro', 'lit prov', 'cal prov', '   - literal: rb', '   - calibrated: rb2']:
            self.assertIn(text, md)

    def test_nothing_to_combine_is_an_error(self):
        import subprocess, tempfile
        here = os.path.dirname(os.path.abspath(__file__))
        script = os.path.join(here, '..', '..', '..', 'experiments', 'report', 'claims.py')
        with tempfile.TemporaryDirectory() as d:
            r = subprocess.run([sys.executable, script, d], capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn('no claims.json', r.stderr)

if __name__ == '__main__':
    unittest.main()
