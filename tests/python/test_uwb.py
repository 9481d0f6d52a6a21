"""The UWB EKFs of the Python module on made-up ranges with known truth: a tag on a 1 m circle
at 0.5 m/s inside four anchors, 5 cm range noise, one range a round 2 m long (an NLOS outlier).
Usage: test_uwb.py"""
import numpy as np

import bracelet
from common import Checks

c = Checks()
anchors = np.array([[0, 0, 0.5], [3, 3, 0.5], [3, 0, 2.5], [0, 3, 2.5]])
rng = np.random.default_rng(7)
n = 1600                          # 40 s, one range every 25 ms, anchors in turn
t = np.arange(n) * 0.025
truth = np.column_stack([1.5 + np.cos(0.5 * t), 1.5 + np.sin(0.5 * t), np.full(n, 1.2)])
k = np.arange(n) % 4
ranges = np.linalg.norm(anchors[k] - truth, axis=1) + rng.normal(0, 0.05, n)
outlier = 803
ranges[outlier] += 2.0

# Robust filter: the whole stream, then the same one range at a time.
f = bracelet.UwbRobustEkf(anchors, settings={'range_sigma_m': 0.05})
out = f.update_batch(np.full(n, 0.025), k, ranges)
p = out['p_nav_m']
late = t > 5
err = np.linalg.norm(p[late] - truth[late], axis=1)
# 5 cm ranges one anchor at a time through this geometry (dilution about 1.5-2): some 7-10 cm; a
# wrong anchor order or frame gives metres.
c.true('robust: RMS error after 5 s %.3f m < 0.1 m' % np.sqrt(np.mean(err ** 2)),
       np.sqrt(np.mean(err ** 2)) < 0.1)
c.true('robust: the 2 m outlier is rejected (%s), its neighbours applied (%s, %s)' %
       (out['status'][outlier], out['status'][outlier - 1], out['status'][outlier + 1]),
       out['status'][outlier] == 'rejected_gate' and out['status'][outlier - 1] == 'applied' and
       out['status'][outlier + 1] == 'applied')
c.true('robust: no position before the first fix (NaN), then initialised',
       np.isnan(p[0]).all() and f.initialised)
g = bracelet.UwbRobustEkf(anchors, settings={'range_sigma_m': 0.05})
steps = []
for i in range(n):
    g.step(0.025, int(k[i]), ranges[i])
    steps.append(g.position if g.initialised else np.full(3, np.nan))
steps = np.array(steps)
c.close('robust: update_batch vs a step() loop', p[late], steps[late], 0.0)
c.true('robust: velocity estimate %.2f m/s (truth 0.5)' % np.linalg.norm(g.velocity),
       abs(np.linalg.norm(g.velocity) - 0.5) < 0.15)

# The paper's filter: rounds of four ranges, no gate (the outlier's round pulls it).
e = bracelet.UwbPaperEkf(anchors)
e.reset([1.5, 1.5, 1.0])
fixes = []
for r0 in range(0, n, 4):
    e.update_round(list(ranges[r0:r0 + 4]), [True] * 4)
    fixes.append((r0 + 3, e.p_nav_m.copy()))
d = np.array([np.linalg.norm(p_ - truth[i]) for i, p_ in fixes])
c.true('paper: median error after 5 s %.3f m < 0.1 m' % np.median(d[t[[i for i, _ in fixes]] > 5]),
       np.median(d[t[[i for i, _ in fixes]] > 5]) < 0.1)
diag = e.last_diag
c.true('paper: one diagnostic per anchor, applied', len(diag) == 4 and
       all(x['status'] == 'applied' for x in diag))
c.true('paper: P positive definite', bool(np.all(np.linalg.eigvalsh(e.P_m2) > 0)))
c.finish()
