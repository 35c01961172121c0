"""The calibrated scenario's learning diagnosis as a table.

  python3 experiments/report/diagnosis.py SWEEP_DIR ORACLE_YAML RESULTS_DIR COMMAND

SWEEP_DIR is the airs_sweep run directory of experiments/plans/diagnose_calibrated.yaml.
Writes RESULTS_DIR/diagnosis.md: per scheme the final utility, SINR and
deadline-met fraction (mean of a run's last episodes, then mean and
Student-t 95% CI over seeds) and the utility relative to MB-oracle, the
Oracle scheme, paired by seed.
"""
import csv, glob, os, subprocess, sys
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rules import WINDOW, est, final_value  # noqa: E402

sweep, oracle_path, res, command = sys.argv[1:5]
oracle = yaml.safe_load(open(oracle_path))
plan = yaml.safe_load(open(os.path.join(sweep, 'plan.yaml')))
order = [s['name'] for s in plan['schemes']]
runs = {}
for ry in sorted(glob.glob(os.path.join(sweep, '*', 'seed*', 'run.yaml'))):
    d = os.path.dirname(ry)
    meta = yaml.safe_load(open(ry))
    if meta.get('exit_code') != 0:
        continue
    rows = list(csv.DictReader(open(os.path.join(d, 'metrics', 'episodes_actor0.csv'))))
    col = lambda k: [float(r[k]) for r in rows]
    scheme, seed = os.path.relpath(d, sweep).split(os.sep)
    runs.setdefault(scheme, {})[int(seed.replace('seed', ''))] = dict(
        U=final_value(col('mean_sum_utility')), S=final_value(col('mean_sinr')),
        M=final_value(col('deadline_met_fraction')), episodes=len(rows), u1=col('mean_sum_utility')[0])
g = lambda v, p=3: 'n/a' if v != v else '%.*g' % (p, v)
fe = lambda e, k=1.0, u='': 'n/a' if e[2] == 0 else ('%s%s' % (g(k * e[0]), u) if e[2] == 1 else '%s%s ± %s%s' % (g(k * e[0]), u, g(k * e[1], 2), u))
ref = runs.get('MB-oracle', {})
L = ['## Learning in the calibrated scenario: where the learned schemes lose', '',
     'Each factor of the Oracle scheme (placement, phases, ratios) learned or model-based in turn, on '
     '`launch/paper_calibrated.yaml`; the Oracle\'s position (%s) m is `airs_oracle`\'s best (ZF-rate phases). '
     'Final value = mean of a run\'s last %d episodes; mean and Student-t 95%% CI over seeds; "of MB-oracle" '
     'is the utility over the same seed\'s MB-oracle run (the Oracle scheme of Fig. 7). Plan: '
     '`experiments/plans/diagnose_calibrated.yaml`.' % (', '.join('%g' % v for v in oracle['best_position_m']), WINDOW), '',
     '| scheme | runs | episodes | final utility (bit/J) | final SINR | deadlines met | of MB-oracle |',
     '|---|---|---|---|---|---|---|']
for s in order:
    d = runs.get(s, {})
    if not d:
        L.append('| %s | 0 | | not run | | | |' % s)
        continue
    rel = est([r['U'] / ref[k]['U'] for k, r in d.items() if k in ref and ref[k]['U'] > 0])
    L.append('| %s | %d | %d | %s | %s | %s | %s |' % (s, len(d), max(r['episodes'] for r in d.values()),
             fe(est([r['U'] for r in d.values()])), fe(est([r['S'] for r in d.values()])),
             fe(est([r['M'] for r in d.values()]), 100, '%'), fe(rel, 100, '%')))

def paired(a, b, key):
    # a over b per seed, then mean and CI over seeds
    ra, rb = runs.get(a, {}), runs.get(b, {})
    return est([ra[k][key] / rb[k][key] for k in sorted(set(ra) & set(rb)) if rb[k][key] > 0])

steps = [('placement, model-based short policy: the start position over the Oracle\'s', 'MB-start', 'MB-oracle', 'U'),
         ('phases at the Oracle\'s position: TD3\'s own (the paper\'s) over coherent ones, in SINR', 'TD3-oracle', 'TD3ratios-oracle', 'S'),
         ('the same in utility', 'TD3-oracle', 'TD3ratios-oracle', 'U'),
         ('TD3 offsets from the coherent phases over coherent phases, in SINR', 'TD3offset-oracle', 'TD3ratios-oracle', 'S'),
         ('the same with the offset penalty (1), in SINR', 'TD3offsetpen-oracle', 'TD3ratios-oracle', 'S'),
         ('ratios: TD3\'s over the model-based ones (both with coherent phases at the Oracle\'s position)', 'TD3ratios-oracle', 'MB-oracle', 'U'),
         ('placement: the DQN\'s over the Oracle\'s (coherent phases, TD3 ratios)', 'DDADSO-ratios', 'TD3ratios-oracle', 'U'),
         ('the paper\'s DDADSO over the Oracle scheme', 'DDADSO', 'MB-oracle', 'U'),
         ('DDADSO with penalised offsets over the Oracle scheme', 'DDADSO-offsetpen', 'MB-oracle', 'U'),
         ('placement: the branching DQN\'s over the Oracle\'s (coherent phases, TD3 ratios)', 'DDADSO-ratios-branching', 'TD3ratios-oracle', 'U'),
         ('the same in SINR, which with coherent phases does not depend on the ratios', 'DDADSO-ratios-branching', 'TD3ratios-oracle', 'S'),
         ('the flat DQN\'s placement in SINR, for comparison', 'DDADSO-ratios', 'TD3ratios-oracle', 'S'),
         ('the branching DQN over the flat one (coherent phases, TD3 ratios)', 'DDADSO-ratios-branching', 'DDADSO-ratios', 'U'),
         ('DDADSO with penalised offsets and the branching DQN over the Oracle scheme', 'DDADSO-offsetpen-branching', 'MB-oracle', 'U'),
         ('coherent phases, TD3 ratios and the branching DQN over the Oracle scheme', 'DDADSO-ratios-branching', 'MB-oracle', 'U')]
L += ['', 'Paired by seed, one factor at a time:', '']
for text, a, b, key in steps:
    e = paired(a, b, key)
    if e[2]:
        L.append('- %s (%s / %s): %s' % (text, a, b, fe(e, 100, '%')))
try:
    commit = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True).stdout.strip()
except Exception:
    commit = '?'
L += ['', 'Command: `%s` at commit %s; runs in `%s/`.' % (command, commit, sweep), '']
open(os.path.join(res, 'diagnosis.md'), 'w').write('\n'.join(L))
print('diagnosis: wrote %s' % os.path.join(res, 'diagnosis.md'))
