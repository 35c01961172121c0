"""The claims table with the literal and the calibrated scenario side by side.

  python3 experiments/report/claims.py RESULTS_DIR

Reads RESULTS_DIR/claims.json (the literal scenario) and, where it exists,
RESULTS_DIR/calibrated/claims.json, both written by report.py, and writes
RESULTS_DIR/claims.md: one row per claim with each scenario's measured value
and verdict, then each scenario's reasons. A claim measured in one scenario
only has "not run" in the other's columns.
"""
import json, os, sys

res = sys.argv[1]
sources = [('literal', os.path.join(res, 'claims.json')), ('calibrated', os.path.join(res, 'calibrated', 'claims.json'))]
tables = [(name, json.load(open(path))) for name, path in sources if os.path.exists(path)]
if not tables:
    sys.exit('claims.py: no claims.json under %s (run experiments/report/report.py first)' % res)

order, paper = [], {}
for _, t in tables:
    for r in t['rows']:
        if r['claim'] not in paper:
            order.append(r['claim'])
            paper[r['claim']] = r['paper']
by = {name: {r['claim']: r for r in t['rows']} for name, t in tables}
names = [name for name, _ in tables]

L = ['## Claims of the paper against this repository', '']
for name, t in tables:
    L.append('**%s scenario.** %s' % (name.capitalize(), t['intro']))
    L.append('')
L += ['| claim | paper | ' + ' | '.join('%s: measured | %s: verdict' % (n, n) for n in names) + ' |',
      '|---|---|' + '---|---|' * len(names)]
for c in order:
    cells = []
    for n in names:
        r = by[n].get(c)
        cells += [r['measured'], r['verdict']] if r else ['not run', '-']
    L.append('| %s | %s | %s |' % (c, paper[c], ' | '.join(cells)))
L += ['', '### Likely reasons', '']
for i, c in enumerate(order, 1):
    L.append('%d. **%s**' % (i, c))
    for n in names:
        r = by[n].get(c)
        if r:
            L.append('   - %s: %s' % (n, r['reason']))
L.append('')
for name, t in tables:
    L.append('%s: %s' % (name.capitalize(), t['provenance']))
    L.append('')
open(os.path.join(res, 'claims.md'), 'w').write('\n'.join(L))
print('claims.py: wrote %s (%s)' % (os.path.join(res, 'claims.md'), ', '.join(names)))
