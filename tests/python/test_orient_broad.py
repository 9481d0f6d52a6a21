"""host-sim orient against the Python module on one BROAD trial: bracelet.orient (the whole
recording), a per-sample update() loop and update_batch, for Madgwick Euler, RK4 and best, and
RK4 in float. host-sim writes 9 decimals, so equality is within 1e-9 per component.
Usage: test_orient_broad.py HOST_SIM BROAD_DIR WORK_DIR"""
import os
import sys

import numpy as np

import bracelet
from common import Checks, run, skip

host_sim, broad, work = sys.argv[1:4]
trial = os.path.join(broad, '01_undisturbed_slow_rotation_A.mat')
if not os.path.exists(trial):
    skip(trial + ' not found (BRACELET_SHARED_DATA)')
os.makedirs(work, exist_ok=True)
TOL = 1e-9  # the CSV's %.9f rounds by at most 5e-10

rec = bracelet.read_imu_recording(trial)
g, a, m, rate = rec['gyr_rad_s'], rec['acc_m_s2'], rec['mag_uT'], rec['rate_hz']
print('%s: %d samples at %.3f Hz' % (rec['name'], len(g), rate))
c = Checks()
c.true('read_imu_recording: N x 3 arrays and a reference', g.shape == a.shape == m.shape and
       g.shape[1] == 3 and rec['ref_q_nav_body'].shape == (len(g), 4))


def host_sim_orient(filt, scalar='double'):
    out = os.path.join(work, '%s-%s.csv' % (filt, scalar))
    run([host_sim, 'orient', '--filter', filt, '--scalar', scalar, trial, '--out', out])
    return np.loadtxt(out, delimiter=',', skiprows=1)


def first_usable():
    for i in range(len(a)):
        q = bracelet.quat_from_acc_mag(a[i], m[i])
        if q is not None:
            return i, q
    raise SystemExit('no usable sample')


for filt in ['madgwick-euler', 'madgwick-rk4', 'best']:
    csv = host_sim_orient(filt)
    c.close('%s: t_s of host-sim orient' % filt, csv[:, 0], rec['t_s'], 1e-6)
    whole = bracelet.orient(g, a, m, rate, filter=filt)
    c.close('%s: bracelet.orient vs host-sim orient' % filt, whole['q_nav_body'], csv[:, 1:], TOL)

    # The same run from the filter classes: the first usable sample starts it (host-sim's rule).
    i0, q0 = first_usable()
    c.true('%s: init sample %d as host-sim' % (filt, i0), i0 == whole['init_sample'])
    if filt == 'best':
        f = bracelet.OrientEskf(sample_period_s=1.0 / rate)
    else:
        f = bracelet.Madgwick(sample_period_s=1.0 / rate, beta_rad_s=0.08,
                              integration='euler' if filt == 'madgwick-euler' else 'rk4')
    f.reset(q0)
    q = np.empty((len(g), 4))
    q[:i0 + 1] = f.q_nav_body
    if filt == 'madgwick-rk4':  # one sample at a time
        for i in range(i0 + 1, len(g)):
            f.update(g[i], a[i], m[i])
            q[i] = f.q_nav_body
        how = 'update() loop'
    else:
        q[i0 + 1:] = f.update_batch(g[i0 + 1:], a[i0 + 1:], m[i0 + 1:])['q_nav_body']
        how = 'update_batch'
    c.close('%s: %s vs host-sim orient' % (filt, how), q, csv[:, 1:], TOL)

csv = host_sim_orient('madgwick-rk4', 'float')
whole = bracelet.orient(g, a, m, rate, filter='madgwick-rk4', scalar='float')
c.close('madgwick-rk4 float: bracelet.orient vs host-sim orient', whole['q_nav_body'], csv[:, 1:],
        TOL)
c.finish()
