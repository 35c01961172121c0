"""Figs. 7-10, the overhead table and the claims table from an experiment profile's runs.

  python3 experiments/report/report.py PROFILE RUNS_DIR RESULTS_DIR PLOTS_DIR COMMAND [SCENARIO]

RUNS_DIR holds fig7..fig10 (airs_sweep run directories), oracle.yaml's
oracle_wall_s.txt and timing.txt; RESULTS_DIR must already hold the aggregates
(airs_sweep aggregate: figN/) and oracle.yaml. Writes RESULTS_DIR/fig7.md ..
fig10.md, overhead.md, claims.md, claims.json (the claims' rows, for
claims.py's side-by-side table) and fig7.png. SCENARIO (literal, the default,
or calibrated) only names the scenario in the text; what the text says about
the AIRS follows the measurements (the Oracle's spread over positions, the
SINR of the sweeps). scripts/run_experiments.sh calls it; its statistical
rules are in rules.py.
"""
import csv, glob, json, math, os, subprocess, sys, datetime
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rules import WINDOW, TOL, SETTLED_FRACTION, POOR_ENERGY_FACTOR, est, final_value, convergence_episode, verdict, poor_runs, relapse_fraction  # noqa: E402

profile, runs, res, plots, command = sys.argv[1:6]
scenario = sys.argv[6] if len(sys.argv) > 6 else 'literal'
SCENARIO_TXT = {'literal': 'the paper scenario (`launch/local.yaml`)',
                'calibrated': 'the calibrated scenario (`launch/paper_calibrated.yaml` through a copy of `launch/local.yaml`)'}[scenario]
def g(v, p=4):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 'n/a'
    return '%.*g' % (p, v)

def fe(e, p=4, pct=False):
    m, c, n = e
    if n == 0:
        return 'n/a'
    k = 100.0 if pct else 1.0
    u = '%' if pct else ''
    if n == 1:
        return '%s%s (n = 1)' % (g(k * m, p), u)
    return '%s%s ± %s%s' % (g(k * m, p), u, g(k * c, 2), u)

def load_run(d):
    ry = yaml.safe_load(open(os.path.join(d, 'run.yaml')))
    if ry.get('exit_code') != 0:
        return None
    rows = list(csv.DictReader(open(os.path.join(d, 'metrics', 'episodes_actor0.csv'))))
    if len(rows) < ry.get('episodes', 0):
        return None
    col = lambda k: [float(r[k]) for r in rows]
    u, e, s = col('mean_sum_utility'), col('mean_sum_energy_j'), col('mean_sinr')
    rss = {}
    for nd in ry.get('nodes', []):
        rss[nd['name']] = nd.get('peak_rss_kb', 0) / 1024.0
    sel = None
    sp = os.path.join(d, 'short_agent_0_summary.yaml')
    if os.path.exists(sp):
        sy = yaml.safe_load(open(sp)) or {}
        ps = sy.get('policy_selection_us')
        if isinstance(ps, dict):
            sel = (ps.get('p50'), ps.get('p99'))
    # the mean offloading ratio over the last WINDOW episodes' steps, and its range there
    ratio = ratio_range = None
    stp = os.path.join(d, 'metrics', 'steps_actor0.csv')
    if os.path.exists(stp):
        first = len(u) - min(WINDOW, len(u))
        xs = []
        with open(stp) as f:
            for row in csv.DictReader(f):
                if int(row['episode']) >= first and row.get('mean_offload_ratio') not in (None, ''):
                    xs.append(float(row['mean_offload_ratio']))
        if xs:
            ratio, ratio_range = sum(xs) / len(xs), (min(xs), max(xs))
    return dict(u=u, e=e, sinr=s, U=final_value(u), E=final_value(e), S=final_value(s), conv=convergence_episode(u),
                conv_last=convergence_episode(u, settled_episodes=WINDOW), wall=float(ry.get('wall_s', 0)), episodes=len(u),
                rss=rss, sel=sel, ratio=ratio, ratio_range=ratio_range)

def load_fig(fig):
    # -> {scheme: {value: {seed: run}}}, value None without a sweep; plus the scheme order and sweep name
    base = os.path.join(runs, fig)
    plan = yaml.safe_load(open(os.path.join(base, 'plan.yaml')))
    out, order, missing = {}, [], []
    for d in sorted(glob.glob(os.path.join(base, '**', 'run.yaml'), recursive=True)):
        d = os.path.dirname(d)
        rel = os.path.relpath(d, base).split(os.sep)
        scheme, seed = rel[0], int(rel[-1].replace('seed', ''))
        value = float(rel[1].split('=', 1)[1]) if len(rel) == 3 else None
        r = load_run(d)
        if r is None:
            missing.append(os.path.relpath(d, base))
            continue
        out.setdefault(scheme, {}).setdefault(value, {})[seed] = r
    schemes_txt = os.path.join(res, fig, 'schemes.txt')
    order = [l.strip() for l in open(schemes_txt)] if os.path.exists(schemes_txt) else sorted(out)
    return out, [s for s in order if s in out], missing

figs = {f: load_fig(f) for f in ['fig7', 'fig8', 'fig9', 'fig10'] if os.path.isdir(os.path.join(runs, f))}
oracle = yaml.safe_load(open(os.path.join(res, 'oracle.yaml')))
genie = oracle['genie_utility_mean']
# Whether the AIRS's position matters in this scenario (the literal one: 0.39 %; the calibrated one: several times).
AIRS_MATTERS = oracle['spread_best_over_worst'] >= 0.05

def per_seed(fig, scheme, value, key):
    d = figs[fig][0].get(scheme, {}).get(value, {})
    return {s: r[key] for s, r in d.items()}

def paired_rel(fig, a, b, value, key, kind):
    # per seed: kind 'lower' -> 1 - a/b; 'higher' -> a/b - 1; over seeds present in both
    pa, pb = per_seed(fig, a, value, key), per_seed(fig, b, value, key)
    xs = []
    for s in sorted(set(pa) & set(pb)):
        xs.append(1 - pa[s] / pb[s] if kind == 'lower' else pa[s] / pb[s] - 1)
    return est(xs)

def sweep_gain(fig, scheme, v0, v1, key, exclude=()):
    # per seed: the value at v1 over the value at v0, minus 1; seeds with a run (scheme, value, seed) in exclude left out
    d = figs[fig][0].get(scheme, {})
    a, b = d.get(v0, {}), d.get(v1, {})
    return est([b[s][key] / a[s][key] - 1 for s in sorted(set(a) & set(b))
                if (scheme, v0, s) not in exclude and (scheme, v1, s) not in exclude])

def mean_at(fig, scheme, value, key='U'):
    return est([r[key] for r in figs[fig][0].get(scheme, {}).get(value, {}).values()])[0]

nseeds = lambda fig: max([len(v) for sc in figs[fig][0].values() for v in sc.values()] or [0])

# ------------------------------------------------------------ Fig. 7
fig7, order7, miss7 = figs['fig7']
subprocess.run(['gnuplot', '-e', "dir='%s/fig7'; out='%s/fig7.png'; genie=%r; title='Fig. 7: convergence (%s profile, mean and 95%% CI over seeds)'"
                % (res, res, genie, profile), os.path.join(plots, 'fig7.gp')], check=False)
L = ['## Fig. 7: convergence of the schemes (%s profile)' % profile, '']
L.append('Training on ' + SCENARIO_TXT + ', %d seeds per scheme, %d episodes of 100 steps. '
         'Lines: per-episode mean over seeds, bands: Student-t 95%% CI over seeds. The dashed line is the Oracle\'s genie '
         'value: `airs_oracle` mean sum utility at its best grid position with per-slot optimal ratios that know the '
         'realised rate (%d realisations per seed, seeds %s). CSVs: `fig7/curves_*.csv`, `fig7/final_*.csv`, `fig7/summary.csv`.'
         % (nseeds('fig7'), max(r['episodes'] for sc in fig7.values() for v in sc.values() for r in v.values()),
            oracle['realisations_per_seed'], ', '.join(str(s) for s in oracle['seeds'])))
L += ['', '![Fig. 7](fig7.png)', '']
L.append('Final value = mean of the last %d episodes of a run. Convergence episode = the first episode from which the '
         '%d-episode moving average of the utility stays within %d%% of the settled value, the mean of the last %d%% of '
         'the run\'s episodes (at least %d); the same rule for every scheme, and it cannot exceed the run length. The last '
         'column applies the same rule with the last %d episodes as the settled value (this report\'s first rule): a '
         'short reference carries the environment\'s own episode-to-episode noise, so even the Oracle, whose policy does '
         'not learn, "converges" late by it.' % (WINDOW, WINDOW, int(TOL * 100), int(SETTLED_FRACTION * 100), WINDOW, WINDOW))
L += ['', '| scheme | seeds | final utility (bit/J) | final energy per step (J) | convergence episode | utility / genie | convergence, last-%d reference |' % WINDOW,
      '|---|---|---|---|---|---|---|']
for s in order7:
    d = fig7[s][None]
    U = est([r['U'] for r in d.values()])
    L.append('| %s | %d | %s | %s | %s | %s | %s |' % (s, len(d), fe(U), fe(est([r['E'] for r in d.values()])),
             fe(est([r['conv'] for r in d.values()]), 3), g(U[0] / genie, 3), fe(est([r['conv_last'] for r in d.values()]), 3)))
b = oracle['best']
L += ['', ('Oracle: best of %d grid positions (%s) m, genie utility %s ± %s bit/J; the best position beats the worst by '
      '%s%% ± %s%% (paired draws), ' + ('so where the AIRS flies decides much of the utility in this scenario. '
      if AIRS_MATTERS else 'so the AIRS position is worth little in this model (Figs. 5 and 6). ') +
      'The Oracle scheme runs the service with the AIRS fixed there and the model-based short policy, which sets the '
      'ratio from the last measured rate (not the genie\'s) and the phases coherent for the UE with the strongest '
      'cascaded channel (the short state carries no direct UE-AP channel, which the genie\'s ZF-rate phases use).') % (oracle['positions_evaluated'],
      ', '.join('%g' % v for v in oracle['best_position_m']), g(genie, 5), g(oracle['genie_utility_ci95'], 2),
      g(100 * oracle['spread_best_over_worst'], 3), g(100 * oracle['spread_ci95'], 2))]
L += ['', 'DADCO is an approximation: the service has no single joint agent, so both agents act every interval '
      '(J = 1 short interval per placement, I = 100 placements per episode) -- two networks at one timescale rather '
      'than one network choosing position, phases and ratios; its DQN epsilon schedule counts decisions, so it '
      'explores 10x fewer episodes than DDADSO\'s.']
if miss7:
    L += ['', 'Unfinished runs left out: ' + ', '.join(miss7)]
open(os.path.join(res, 'fig7.md'), 'w').write('\n'.join(L) + '\n')

# ------------------------------------------------------------ Figs. 8-10
def sweep_md(fig, title, pname, metrics, note):
    data, order, miss = figs[fig]
    values = sorted({v for s in data.values() for v in s})
    L = ['## %s (%s profile)' % (title, profile), '']
    L.append('%d seed(s) per point, %d episodes per run; final value = mean of the last %d episodes, then mean and '
             'Student-t 95%% CI over seeds (none with one seed). %s CSVs: `%s/final_*.csv`, `%s/summary.csv`; curves per '
             'point: `%s/curves_*.png`.' % (nseeds(fig), max(r['episodes'] for sc in data.values() for v in sc.values() for r in v.values()),
             WINDOW, note, fig, fig, fig))
    L += ['', '![%s](%s/final.png)' % (title.split(':')[0], fig), '']
    for key, label in metrics:
        L += ['%s:' % label, '', '| scheme | ' + ' | '.join('%s = %g' % (pname, v) for v in values) + ' |',
              '|---|' + '---|' * len(values)]
        for s in order:
            L.append('| %s | ' % s + ' | '.join(fe(est([r[key] for r in data[s].get(v, {}).values()])) for v in values) + ' |')
        L.append('')
    if miss:
        L += ['Unfinished runs left out: ' + ', '.join(miss), '']
    open(os.path.join(res, fig + '.md'), 'w').write('\n'.join(L) + '\n')
    return values

v8 = sweep_md('fig8', 'Fig. 8: energy and utility versus the number of AIRS elements', 'N_A',
              [('U', 'Final mean sum utility (bit/J)'), ('E', 'Final mean sum energy per step (J)')],
              'WO-AIRS pins N_A = 0 at every point (its columns are the same runs\' seeds, a flat reference).') if 'fig8' in figs else []
v9 = sweep_md('fig9', 'Fig. 9: SINR and utility versus the number of DIRS elements', 'N_D',
              [('S', 'Final mean SINR'), ('U', 'Final mean sum utility (bit/J)')], '') if 'fig9' in figs else []
v10 = sweep_md('fig10', 'Fig. 10: utility versus the number of UEs', 'K',
               [('U', 'Final mean sum utility (bit/J)'), ('E', 'Final mean sum energy per step (J)')],
               'Every run has M = 16 AP antennas (zero-forcing needs M >= K). Model-based is no learner: the model-based '
               'short policy, which knows the interval\'s channels, with the AIRS fixed at its start position, a '
               'per-interval genie reference for what any policy can reach at each K.') if 'fig10' in figs else []

# ------------------------------------------------------------ overhead
paper_oh = {'DDADSO': (1256, 1.42, 90), 'DDPG-DDADSO': (924, 1.31, 443), 'DICO-WO-AD': (768, 0.82, 450), 'DADCO': (818, 0.83, 480)}
L = ['## Overhead per scheme (%s profile, Fig. 7 runs)' % profile, '',
     'Peak RSS per node from each run\'s `run.yaml` (ru_maxrss of the process, MB), mean over seeds; policy selection '
     'time: the short agent\'s median (p50) and p99 time from state received to action chosen, from '
     '`short_agent_0_summary.yaml` `policy_selection_us`, mean over seeds; convergence episode as in Fig. 7. The paper\'s '
     'values (Table IV: MEC server memory, policy selection time, convergence episode; Windows PC) are given for '
     'comparison; its memory is of one process holding every network, ours is split over four processes.', '',
     '| scheme | env_node MB | short_agent_node MB | long_agent_node MB | learner MB | total MB | policy selection p50 / p99 (µs) | convergence episode | paper: memory MB, selection ms, convergence |',
     '|---|---|---|---|---|---|---|---|---|']
for s in order7:
    d = fig7[s][None].values()
    cells = [fe(est([r['rss'].get(n, float('nan')) for r in d]), 4) for n in ['env_node', 'short_agent_node', 'long_agent_node', 'learner']]
    cells.append(fe(est([sum(r['rss'].values()) for r in d]), 4))
    sel50 = est([r['sel'][0] for r in d if r['sel']]); sel99 = est([r['sel'][1] for r in d if r['sel']])
    p = paper_oh.get(s)
    L.append('| %s | %s | %s / %s | %s | %s |' % (s, ' | '.join(cells), g(sel50[0], 3), g(sel99[0], 3),
             fe(est([r['conv'] for r in d]), 3), '%d, %.2f, %d' % p if p else '-'))

# run time and the paper-profile estimate
def rate(fig, scheme, value):
    # seconds of wall time per episode of this scheme at this value (nearest measured values interpolated)
    d = figs[fig][0].get(scheme, {})
    meas = {v: sum(r['wall'] for r in x.values()) / sum(r['episodes'] for r in x.values()) for v, x in d.items() if x}
    if not meas:
        return None
    if value in meas or value is None:
        return meas.get(value, list(meas.values())[0])
    ks = sorted(meas)
    lo = max([k for k in ks if k <= value] or [ks[0]]); hi = min([k for k in ks if k >= value] or [ks[-1]])
    if lo == hi:
        return meas[lo]
    return meas[lo] + (meas[hi] - meas[lo]) * (value - lo) / (hi - lo)

timing = {}
tf = os.path.join(runs, 'timing.txt')
if os.path.exists(tf):
    for line in open(tf):
        k, v = line.split()
        timing[k] = int(v)
est_total, est_rows = 0.0, []
for fig in ['fig7', 'fig8', 'fig9', 'fig10']:
    if fig not in figs:
        continue
    plan = yaml.safe_load(open(os.path.join('experiments', 'plans', fig + '.yaml')))
    pp = plan['profiles']['paper']
    eps, seeds = pp.get('episodes', plan['episodes']), pp.get('seeds', plan['seeds'])
    seeds = seeds if isinstance(seeds, int) else len(seeds)
    values = pp.get('values', plan.get('sweep', {}).get('values', [None]))
    run_s = 0.0
    for sc in plan['schemes']:
        for v in values:
            r = rate(fig, sc['name'], None if v is None else float(v))
            if r is not None:
                run_s += r * eps * seeds
    est_rows.append((fig, len(plan['schemes']) * len(values) * seeds, eps, run_s / 2))
    est_total += run_s / 2
plan_s = {f: sum(r['wall'] for sc in figs[f][0].values() for v in sc.values() for r in v.values()) / 2
          for f in ['fig7', 'fig8', 'fig9', 'fig10'] if f in figs}
of = os.path.join(runs, 'oracle_wall_s.txt')
oracle_s = float(open(of).read().split()[0]) if os.path.exists(of) else None
L += ['', '### Run time', '']
if profile == 'paper':
    total_s = sum(plan_s.values()) + (oracle_s or 0.0)
    L += ['Measured time of this profile, however many calls it took (an interrupted call reruns only its unfinished runs, '
          'whose lost time is not counted): the Oracle search %s, then per plan the sum of its runs\' `run.yaml` wall_s, '
          'halved for two runs at a time: %s; in all **%.2f h** on this 2-core machine.'
          % ('%d s' % oracle_s if oracle_s is not None else '(time not recorded)',
             ', '.join('%s %d s (%.2f h)' % (f, v, v / 3600) for f, v in plan_s.items()), total_s / 3600), '']
L += ['Measured wall time of this profile (`runs/experiments_%s/timing.txt`, two runs at a time on the 2-core machine): '
      % profile + ', '.join('%s %d s' % (k, v) for k, v in timing.items()) + ' (the last call only: runs finished by an '
      'earlier call are skipped and take no time). Sum over each plan\'s runs of their `run.yaml` wall_s, halved for two '
      'at a time: ' + ', '.join('%s %d s' % (f, v) for f, v in plan_s.items()) + '.', '']
if profile != 'paper':
    L += [
      'Estimated time of the paper profile (`bash scripts/run_experiments.sh paper`, not run): each scheme\'s measured '
      'wall seconds per episode in this profile (interpolated linearly between measured sweep points), times the paper '
      'profile\'s episodes and seeds, summed over runs and halved for two runs at a time:', '',
      '| plan | runs | episodes per run | estimated wall time |', '|---|---|---|---|']
    for fig, n, eps, sec in est_rows:
        L.append('| %s | %d | %d | %.1f h |' % (fig, n, eps, sec / 3600))
    L.append('| all | | | %.1f h (%.1f days) |' % (est_total / 3600, est_total / 86400))
open(os.path.join(res, 'overhead.md'), 'w').write('\n'.join(L) + '\n')

# ------------------------------------------------------------ claims
rows = []
def claim(text, paper_txt, e, paper, reason, pct=True):
    rows.append((text, paper_txt, fe(e, 3, pct), verdict(e, paper), reason))

learned = [x for x in ['DDADSO', 'DDPG-DDADSO', 'DICO-WO-AD', 'DADCO'] if x in fig7]
finals = [est([r['U'] for r in fig7[x][None].values()])[0] for x in learned]
learned_spread = (max(finals) / min(finals) - 1) if finals else float('nan')
if AIRS_MATTERS:
    gaps = ', '.join('%s %s%%' % (x, g(100 * f / mean_at('fig7', 'Oracle', None), 3)) for x, f in zip(learned, finals)) \
        if 'Oracle' in fig7 else ''
    AIRS_WEAK = ('here the AIRS matters (the Oracle\'s best position beats its worst by %s%%); the learned schemes\' final '
                 'utilities differ by %s%%%s' % (g(100 * oracle['spread_best_over_worst'], 3), g(100 * learned_spread, 2),
                                                 ' (of the Oracle scheme\'s: %s)' % gaps if gaps else ''))
else:
    AIRS_WEAK = ('the AIRS path is ~30 dB below the direct link with the paper\'s path-loss laws (Fig. 5) and the Oracle\'s best '
                 'position beats its worst by only %s%%: placement and phases barely change the rates, so every learned scheme '
                 'ends with the same offloading ratios (final utilities within %s%% of each other)'
                 % (g(100 * oracle['spread_best_over_worst'], 2), g(100 * learned_spread, 2)))
claim('DDADSO uses less energy than DICO W/O AD (Fig. 7)', '25.27% lower', paired_rel('fig7', 'DDADSO', 'DICO-WO-AD', None, 'E', 'lower'), 0.2527, AIRS_WEAK)
claim('DDADSO uses less energy than DADCO (Fig. 7)', '15.25% lower', paired_rel('fig7', 'DDADSO', 'DADCO', None, 'E', 'lower'), 0.1525,
      'DADCO here is two networks acting every interval (an approximation); ' + AIRS_WEAK)
claim('DDADSO has higher utility than DICO W/O AD (Fig. 7)', '75.50% higher', paired_rel('fig7', 'DDADSO', 'DICO-WO-AD', None, 'U', 'higher'), 0.755, AIRS_WEAK)
oracle7 = fig7.get('Oracle', {}).get(None, {})
oracle_conv, oracle_conv_last = est([r['conv'] for r in oracle7.values()]), est([r['conv_last'] for r in oracle7.values()])
def relapses(scheme):
    xs = [relapse_fraction(r['u']) for r in fig7.get(scheme, {}).get(None, {}).values()]
    return est([x for x in xs if x is not None])
RULE = ('by our rule (%d-episode moving average within %d%% of the mean of the last %d%% of the episodes; the Oracle, '
        'which does not learn, scores %s by it)' % (WINDOW, int(TOL * 100), int(SETTLED_FRACTION * 100), fe(oracle_conv, 3)))
for s, pc in [('DDADSO', 90), ('DDPG-DDADSO', 443), ('DICO-WO-AD', 450), ('DADCO', 480)]:
    d = fig7.get(s, {}).get(None, {})
    e = est([r['conv'] for r in d.values()])
    n_ep = max([r['episodes'] for r in d.values()] or [0])
    if e[2] == 0:
        v = 'not measured'
    elif e[2] > 1 and abs(e[0] - pc) <= e[1]:
        v = 'holds (paper value inside the CI)'
    elif e[0] < pc:
        v = 'does not hold (converges sooner)'
    else:
        v = 'does not hold (converges later)'
    rel = relapses(s)
    rows.append(('Convergence episode of %s (Table IV)' % s, '%d' % pc, fe(e, 3), v,
                 RULE + ('; after episode 50, %s of its 10-episode blocks fall below 80%% of the settled utility'
                         % fe(rel, 2, True) if rel[2] else '') +
                 '; with the last 10 episodes as the reference it is %s (the Oracle %s%s); runs of %d episodes cannot show '
                 'a later convergence' % (fe(est([r['conv_last'] for r in d.values()]), 3), fe(oracle_conv_last, 3),
                                          ': that reference measures the episodes\' noise'
                                          if oracle_conv_last[0] > 2 * oracle_conv[0] else '', n_ep)))
if 'DDADSO' in fig7:
    rel_d = relapses('DDADSO')
    for s in ['DDPG-DDADSO', 'DICO-WO-AD', 'DADCO']:
        if s not in fig7:
            continue
        a, b = fig7['DDADSO'][None], fig7[s][None]
        e = est([b[k]['conv'] - a[k]['conv'] for k in sorted(set(a) & set(b))])
        paper_d = {'DDPG-DDADSO': 353, 'DICO-WO-AD': 360, 'DADCO': 390}[s]
        if e[2] > 1 and abs(e[0] - paper_d) <= e[1]:
            v = 'holds (paper value inside the CI)'
        elif e[2] > 1 and abs(e[0]) <= e[1]:
            v = 'does not hold (no difference resolved)'
        elif e[0] > 0:
            v = 'direction only' if abs(e[0] - paper_d) > (e[1] if e[2] > 1 else 0.25 * paper_d) else 'holds'
        else:
            v = 'does not hold (DDADSO converges later)'
        why = {'DDPG-DDADSO': 'the same networks with one critic, no target smoothing and no delayed actor',
               'DICO-WO-AD': 'the same TD3-VAE agent with the AIRS held at its start' +
                             ('' if AIRS_MATTERS else '; the AIRS position barely changes the rates, so the two learn alike'),
               'DADCO': 'both agents act every interval (our approximation of one joint agent), so the DQN explores '
                        '10x fewer episodes and the TD3 agent sees the AIRS move every interval'}[s]
        rel_s = relapses(s)
        rows.append(('DDADSO converges sooner than %s (episodes saved, Table IV)' % s, '%d' % paper_d, fe(e, 3), v,
                     'paired by seed; %s' % why + ('; blocks below 80%% of the settled utility after episode 50: DDADSO %s, '
                                                  '%s %s' % (fe(rel_d, 2, True), s, fe(rel_s, 2, True))
                                                  if rel_d[2] and rel_s[2] else '')))
def first_last(fig, scheme, value):
    d = figs[fig][0].get(scheme, {}).get(value, {})
    return (est([r['u'][0] for r in d.values()])[0], est([r['U'] for r in d.values()])[0])
if v8:
    lo, hi = min(v8), max(v8)
    data8 = figs['fig8'][0]
    energy8 = {(sc, v, sd): r['E'] for sc, x in data8.items() for v, y in x.items() for sd, r in y.items()}
    poor8 = poor_runs(energy8, lambda k: k[2])
    n_runs8 = len(energy8)
    ratio8 = est(list(poor8.values()))
    clean8 = {s: sweep_gain('fig8', s, lo, hi, 'U', poor8) for s in figs['fig8'][1]}   # without the poor-optimum runs
    sinr8 = {s: sweep_gain('fig8', s, lo, hi, 'S') for s in figs['fig8'][1]}            # the SINR the AIRS adds
    airs_sinr_small = all(e[2] and abs(e[0]) < 0.01 for e in sinr8.values())
    for s, pc in [('DDADSO', 0.47), ('DICO-WO-AD', 0.3889), ('DADCO', 0.33), ('Fixed-AIRS', 0.3056), ('Random-AIRS', 0.0455)]:
        mine = sorted((v, sd) for (sc, v, sd) in poor8 if sc == s)
        clean = clean8.get(s, (float('nan'), float('nan'), 0))
        why = ('%d of the figure\'s %d runs end in a poor optimum (final energy %s times the median of the same seed\'s '
               'runs; flagged above %gx), at no particular N_A' % (len(poor8), n_runs8, fe(ratio8, 2), POOR_ENERGY_FACTOR) +
               ('; of this scheme\'s: %s' % ', '.join('N_A = %g seed %d' % x for x in mine) if mine else '; none of this scheme\'s') +
               ('; without them the gain is %s' % fe(clean, 2, True) if clean[2] else '') +
               ('. These runs, not the AIRS, set the gains: the AIRS adds < 1%% SINR even at N_A = %g (Fig. 5)' % hi
                if airs_sinr_small else '. The mean SINR of this scheme\'s runs grows %s from N_A = %g to %g'
                % (fe(sinr8[s], 2, True), lo, hi) if s in sinr8 and sinr8[s][2] else ''))
        claim('Utility gain of %s from N_A = %g to %g (Fig. 8)' % (s, lo, hi), '%.2f%%' % (100 * pc), sweep_gain('fig8', s, lo, hi, 'U'), pc, why)
if v10:
    lo, hi = min(v10), max(v10)
    e = sweep_gain('fig10', 'DDADSO', lo, hi, 'U')
    u0, uf = first_last('fig10', 'DDADSO', hi)
    why = ('DDADSO ends at %s bit/J at K = %g against %s in its uniform-exploration episode 1 (%sx)'
           % (g(uf, 3), hi, g(u0, 3), g(uf / u0, 3) if u0 > 0 else 'n/a'))
    if 'Model-based' in figs['fig10'][0]:
        em = sweep_gain('fig10', 'Model-based', lo, hi, 'U')
        m_lo, m_hi = mean_at('fig10', 'Model-based', lo), mean_at('fig10', 'Model-based', hi)
        s_lo, s_hi = mean_at('fig10', 'Model-based', lo, 'S'), mean_at('fig10', 'Model-based', hi, 'S')
        why = ('mostly the physics: the model-based optimiser, which knows the channels and optimises every interval, '
               'itself goes from %s to %s bit/J (%sx). With M = 16 antennas, zero-forcing %g UEs leaves M - K + 1 = %g '
               'degrees of freedom instead of %g, and the mean SINR falls from %s to %s, so most deadlines are missed '
               'whatever the ratios. ' % (g(m_lo, 3), g(m_hi, 3), g(em[0] + 1, 3), hi, 16 - hi + 1, 16 - lo + 1,
                                          g(s_lo, 3), g(s_hi, 3)) + why +
               ' (%s%% of the model-based value)' % (g(100 * uf / m_hi, 2) if m_hi > 0 else 'n/a'))
    rows.append(('Utility of DDADSO at K = %g over K = %g (Fig. 10)' % (hi, lo), '2.45x', fe((e[0] + 1, e[1], e[2]), 3) + ' (ratio)',
                 verdict(e, 1.45), why))
if v9:
    lo, hi = min(v9), max(v9)
    drops = {s: sweep_gain('fig9', s, lo, hi, 'U') for s in figs['fig9'][1]}
    rows.append(('Every scheme loses utility from N_D = %g to %g (Fig. 9)' % (lo, hi), 'all decrease',
                 '; '.join('%s %s' % (s, fe(e, 3, True)) for s, e in drops.items()),
                 ('holds (resolved for %d of %d)' % (sum(1 for e in drops.values() if e[2] > 1 and e[0] + e[1] < 0), len(drops)))
                 if all(e[0] < 0 for e in drops.values()) else 'does not hold',
                 'a larger DIRS reflects more of the UEs\' own signals and the SINR falls (table above)' +
                 ('; at N_D = %g some learned policies end missing every deadline (utility 0), which exaggerates the drop' % hi
                  if any(r['U'] == 0 for s in figs['fig9'][1] for r in figs['fig9'][0][s].get(hi, {}).values()) else '')))
    sinr_hi = [est([r['S'] for r in figs['fig9'][0][s].get(hi, {}).values()])[0] for s in figs['fig9'][1]]
    best_hi = max(figs['fig9'][1], key=lambda s: est([r['U'] for r in figs['fig9'][0][s].get(hi, {}).values()])[0])
    others = [s for s in figs['fig9'][1] if s != 'DDADSO']
    margins = {s: paired_rel('fig9', 'DDADSO', s, hi, 'U', 'higher') for s in others}
    unresolved = [s for s, e in margins.items() if not (e[2] > 1 and e[0] - e[1] > 0)]
    if 'DDADSO' not in figs['fig9'][1]:
        v9b = 'not measured'
    elif best_hi != 'DDADSO':
        v9b = 'does not hold'
    elif unresolved:
        v9b = 'not resolved (DDADSO ranks first; its margin over %s is inside the CI)' % ', '.join(unresolved)
    else:
        v9b = 'holds'
    rows.append(('DDADSO has the largest utility at large N_D (Fig. 9)', 'DDADSO best',
                 'best at N_D = %g: %s; DDADSO over ' % (hi, best_hi) + ', '.join('%s %s' % (s, fe(e, 2, True)) for s, e in margins.items()),
                 v9b, ('%s, paired by seed; the schemes\' mean SINRs at N_D = %g differ by at most %s%%'
                       % ('one seed' if nseeds('fig9') == 1 else '%d seeds' % nseeds('fig9'), hi,
                          g(100 * (max(sinr_hi) / min(sinr_hi) - 1), 2))) +
                 (' (the AIRS hardly changes it), so the ranking is that of the learned ratios'
                  if max(sinr_hi) / min(sinr_hi) - 1 < 0.01 else '')))
L = ['## Claims of the paper against this repository (%s profile)' % profile, '',
     ('These are **quick-profile numbers** (%d seed(s) for Fig. 7, one seed per sweep point, 30-50 episodes instead of 600, the end points of each sweep): '
      'the intervals are wide and the convergence episodes are bounded by the short runs. ' % nseeds('fig7')) if profile == 'quick' else
     ('%s profile: %d seeds for Fig. 7, %d per sweep point; Fig. 7 trains %d episodes, each sweep run %d (Figs. 8-10 start '
      'from scratch at every point). ' % (profile, nseeds('fig7'), min(nseeds(f) for f in figs if f != 'fig7'),
      max(r['episodes'] for sc in fig7.values() for v in sc.values() for r in v.values()),
      max(r['episodes'] for f in figs if f != 'fig7' for sc in figs[f][0].values() for v in sc.values() for r in v.values()))),
     'Relative differences are computed per seed (same scenario seed, hence the same UE placement, for both schemes) and '
     'then averaged, with a Student-t 95% CI over seeds ("n = 1": a single seed, no interval). Verdict: "holds" when the '
     'paper\'s value lies inside our CI (or, with one seed, within 25% of ours); "direction only" when the sign agrees but '
     'the size does not; "does not hold" when the sign differs or the CI contains zero.', '',
     '| claim | paper | measured | verdict | likely reason |', '|---|---|---|---|---|']
for r in rows:
    L.append('| %s | %s | %s | %s | %s |' % r)
try:
    commit = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(['git', 'status', '--porcelain', '--untracked-files=no', '--', '.', ':!results'], capture_output=True, text=True).stdout.strip()
except Exception:
    commit, dirty = '?', ''
L += ['', 'Provenance: `%s` at commit %s%s, %s UTC; plans `experiments/plans/fig7..fig10.yaml` (profile `%s`), '
      'runs in `%s/`, Oracle `%s/oracle.yaml` (`airs_oracle --config %s --seeds %s --realisations %d --phases %s`).'
      % (command, commit, ' (with local changes)' if dirty else '', datetime.datetime.utcnow().strftime('%Y-%m-%d %H:%M'),
         profile, runs, res, os.path.relpath(oracle['scenario_file']) if os.path.isabs(oracle['scenario_file'])
         else oracle['scenario_file'], ','.join(str(s) for s in oracle['seeds']), oracle['realisations_per_seed'],
         oracle.get('phase_objective', 'channel_power'))]
open(os.path.join(res, 'claims.md'), 'w').write('\n'.join(L) + '\n')
json.dump({'scenario': scenario, 'profile': profile, 'intro': L[2], 'provenance': L[-1],
           'rows': [dict(zip(['claim', 'paper', 'measured', 'verdict', 'reason'], r)) for r in rows]},
          open(os.path.join(res, 'claims.json'), 'w'), indent=1, ensure_ascii=False)
print('run_experiments: wrote %s/fig7.md fig8.md fig9.md fig10.md overhead.md claims.md' % res)

# ------------------------------------------------------------ what each figure shows
def shows(fig, text):
    with open(os.path.join(res, fig + '.md'), 'a') as f:
        f.write('**What it shows.** ' + text + '\n')

lr7 = [r['ratio'] for s in learned for r in fig7[s][None].values() if r['ratio'] is not None]
or7 = [r['ratio'] for r in fig7.get('Oracle', {}).get(None, {}).values() if r['ratio'] is not None]
if learned:
    conv_txt = ', '.join('%s %s' % (s, fe(est([r['conv'] for r in fig7[s][None].values()]), 3)) for s in order7 if s in learned)
    ddadso_u = mean_at('fig7', 'DDADSO', None) if 'DDADSO' in fig7 else float('nan')
    shows('fig7', (('The four learned schemes end within %s%% of each other in utility (DDADSO at %s%% of the genie value%s), '
           'because the AIRS barely changes the rates here (the Oracle\'s best position beats its worst by %s%%). '
           if learned_spread < 0.05 and not AIRS_MATTERS else
           'The learned schemes\' final utilities differ by %s%% (DDADSO at %s%% of the genie value%s); the Oracle\'s best '
           'position beats its worst by %s%%, so placement and phases matter here. '
           if AIRS_MATTERS else
           'The learned schemes\' final utilities differ by %s%% (DDADSO at %s%% of the genie value%s): in runs this short '
           'not all of them have settled (the Oracle\'s best position beats its worst by only %s%%). ') +
          'They differ in how they get there: convergence episodes %s. %s%s') % (
              g(100 * learned_spread, 2), g(100 * ddadso_u / genie, 3),
              ', the Oracle scheme at %s%%' % g(100 * mean_at('fig7', 'Oracle', None) / genie, 3) if 'Oracle' in fig7 else '',
              g(100 * oracle['spread_best_over_worst'], 2), conv_txt,
              ('After episode 50, DDPG-DDADSO\'s 10-episode means fall below 80%% of its settled utility in %s of the '
               'blocks, against %s for DDADSO: one critic without target smoothing is the least stable learner.'
               % (fe(relapses('DDPG-DDADSO'), 2, True), fe(relapses('DDADSO'), 2, True)))
              if 'DDPG-DDADSO' in fig7 and relapses('DDPG-DDADSO')[2] and relapses('DDADSO')[2] else '',
              ((' What they learn is mostly one decision: ' if 2 * sum(1 for x in lr7 if x >= 0.99) >= len(lr7) else ' ') +
               '%d of the %d learned runs end offloading (nearly) every bit '
               '(mean offloading ratio >= 0.99 over the last %d episodes%s)' % (sum(1 for x in lr7 if x >= 0.99), len(lr7), WINDOW,
                                        '; the others: ' + ', '.join('%.2f' % x for x in sorted(x for x in lr7 if x < 0.99))
                                        if any(x < 0.99 for x in lr7) else '') +
               (', a corner of the action space that does not depend on the AIRS.' if not AIRS_MATTERS else '.') +
               (' The Oracle scheme\'s model-based ratios average %s and reach %s%% more utility than DDADSO (means over seeds): %s'
                % (fe(est(or7), 3), g(100 * (mean_at('fig7', 'Oracle', None) / ddadso_u - 1), 2),
                   'the learned corner is near the optimum but not at it.' if mean_at('fig7', 'Oracle', None) < 1.1 * ddadso_u
                   else 'the learned policies are far from it.') if or7 and 'DDADSO' in fig7 and ddadso_u > 0 else ''))
              if lr7 else ''))
if 'Oracle' in fig7:
    # every scheme's final utility over the Oracle scheme's, paired by seed
    of_oracle = [(x, paired_rel('fig7', x, 'Oracle', None, 'U', 'higher')) for x in order7 if x != 'Oracle']
    of_oracle = [(x, (e[0] + 1.0, e[1], e[2])) for x, e in of_oracle if e[2]]
    if of_oracle:
        shows('fig7', 'Final utility over the Oracle scheme\'s, paired by seed: %s.'
              % '; '.join('%s %s' % (x, fe(e, 3, True)) for x, e in of_oracle))
if v8:
    lo, hi = min(v8), max(v8)
    pr = [data8[sc][v][sd] for (sc, v, sd) in poor8 if data8[sc][v][sd]['ratio'] is not None]
    good = [r['ratio'] for sc, x in data8.items() for v, y in x.items() for sd, r in y.items()
            if (sc, v, sd) not in poor8 and r['ratio'] is not None]
    poor_ratio_txt = ''
    if pr and good:
        lo_r, hi_r = min(r['ratio_range'][0] for r in pr), max(r['ratio_range'][1] for r in pr)
        pm = est([r['ratio'] for r in pr])
        poor_ratio_txt = (': their mean offloading ratio over the last %d episodes is %s (steps from %.4f to %.4f, under '
                          'exploration noise), against a median of %.3f for the other runs'
                          % (WINDOW, fe(pm, 3), lo_r, hi_r, sorted(good)[len(good) // 2]))
        if hi_r - lo_r < 0.05 and pm[0] < 1:
            poor_ratio_txt += ('; so narrow a range means saturated ratios, consistent with one UE of %d stuck computing '
                               'locally (ratio 0) while the others offload everything, a corner the policy does not leave'
                               % int(round(1.0 / (1.0 - pm[0]))))
    clean_gains = ['%s %s' % (s, fe(e, 2, True)) for s, e in clean8.items() if e[2]]
    clean_flat = all(e[2] and abs(e[0]) <= max(e[1], 0.05) for e in clean8.values())
    sinr_txt = '; '.join('%s %s' % (s, fe(e, 2, True)) for s, e in sinr8.items() if e[2])
    shows('fig8', (('Utility is flat in N_A once the runs below are left out (every paired gain within 5%% or its interval), '
                   'the AIRS adding < 1%% SINR (Fig. 5). ' if clean_flat and airs_sinr_small else
                   'The AIRS adds < 1%% SINR (Fig. 5); the utility\'s changes with N_A here are learning\'s, not the AIRS\'s. '
                   if airs_sinr_small else
                   ('The mean SINR grows with N_A (paired, from N_A = %g to %g: ' % (lo, hi)) + sinr_txt.replace('%', '%%') + '). ') +
          ('%d of the %d runs end in a poor optimum (energy %s times their seed\'s median) at scattered points, and '
           'they make the wide intervals%s. Leaving those out, the paired utility gain' % (len(poor8), n_runs8, fe(ratio8, 2), poor_ratio_txt)
           if poor8 else 'None of the %d runs ends in a poor optimum (energy above %gx its seed\'s median). The paired utility gain'
           % (n_runs8, POOR_ENERGY_FACTOR)).replace('%', '%%') +
          ' from N_A = %g to %g is %s.') % (lo, hi, '; '.join(clean_gains) if clean_gains else 'not measurable'))
if v9:
    lo, hi = min(v9), max(v9)
    ref = figs['fig9'][1][0]
    s9 = {v: [mean_at('fig9', x, v, 'S') for x in figs['fig9'][1]] for v in (lo, hi)}
    same9 = all(max(xs) / min(xs) - 1 < 0.01 for xs in s9.values() if min(xs) > 0)
    txt = ('The SINR falls from %s at N_D = %g to %s at %g (%s), %s (the jamming IRS reflects more of the '
           'UEs\' own signals as it grows), and the utility with it: %s. '
           % (g(mean_at('fig9', ref, lo, 'S'), 3), lo, g(mean_at('fig9', ref, hi, 'S'), 3), hi, ref,
              'the same for every scheme' if same9 else
              'the schemes\' SINRs differ by up to %s%% at N_D = %g' % (g(100 * (max(s9[hi]) / min(s9[hi]) - 1), 2), hi),
              '; '.join('%s %s' % (s, fe(e, 2, True)) for s, e in drops.items())))
    if 'DDPG-DDADSO' in figs['fig9'][0] and 'DDADSO' in figs['fig9'][0]:
        txt += ('DDPG-DDADSO reaches %s%% of DDADSO\'s utility at N_D = %g in these %d-episode runs (it learns slowest, Fig. 7).'
                % (g(100 * mean_at('fig9', 'DDPG-DDADSO', lo) / mean_at('fig9', 'DDADSO', lo), 2), lo,
                   max(r['episodes'] for sc in figs['fig9'][0].values() for v in sc.values() for r in v.values())))
    shows('fig9', txt)
if v10 and 'DDADSO' in figs['fig10'][0]:
    peak = max(v10, key=lambda v: mean_at('fig10', 'DDADSO', v))
    if peak == min(v10):
        txt = ('DDADSO\'s sum utility falls from %s bit/J at K = %g to %s at K = %g. '
               % (g(mean_at('fig10', 'DDADSO', peak), 3), peak, g(mean_at('fig10', 'DDADSO', max(v10)), 3), max(v10)))
    else:
        txt = ('DDADSO\'s sum utility rises from K = %g to a peak at K = %g (%s bit/J) and then falls to %s at K = %g. '
               % (min(v10), peak, g(mean_at('fig10', 'DDADSO', peak), 3), g(mean_at('fig10', 'DDADSO', max(v10)), 3), max(v10)))
    if 'Model-based' in figs['fig10'][0]:
        txt += ('The model-based reference, which knows the channels, follows the same shape (peak %s bit/J), so most of the fall '
                'is zero-forcing running out of antennas; learning loses more as K grows: DDADSO reaches %s of it.'
                % (g(max(mean_at('fig10', 'Model-based', v) for v in v10), 3),
                   ', '.join('%s%% at K = %g' % (g(100 * mean_at('fig10', 'DDADSO', v) / mean_at('fig10', 'Model-based', v), 2), v)
                             for v in v10)))
    shows('fig10', txt)
