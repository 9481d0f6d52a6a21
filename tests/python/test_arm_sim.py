"""The arm methods of the Python module against host-sim on a simulated recording
(host-sim simulate --motion 1 --profile paper --seed 3):
  - host-sim eval-fusion --json (best, imu_rk4, uwb; RMSE printed to 1e-4 cm) and eval-arm
    (imu_euler, imu_uwb, imu_uwb_corrected; printed to 1e-2 cm) against the per-axis RMSE numpy
    computes from bracelet.run_arm's trajectories: equal within the printed rounding;
  - the filter classes driven sample by sample here (ArmImuOnly for imu_euler and imu_rk4,
    UwbPaperEkf rounds for uwb and into ImuUwbArm for imu_uwb and imu_uwb_corrected, ArmFusion
    for best), as host-sim's glue drives the kernels: equal to run_arm's trajectories (and
    orientations) within 1e-9 m.
Usage: test_arm_sim.py HOST_SIM WORK_DIR"""
import json
import os
import re
import sys

import numpy as np

import bracelet
from common import Checks, run

host_sim, work = sys.argv[1:3]
rec_dir = os.path.join(work, 'rec')
run([host_sim, 'simulate', '--motion', '1', '--profile', 'paper', '--seed', '3', '--out', rec_dir])
rec = bracelet.read_recording(rec_dir)
ua, fa, ref = rec['imu_upper_arm'], rec['imu_forearm'], rec['reference']
arm, ids, anchors = rec['arm'], list(rec['anchors'][:, 0]), rec['anchors'][:, 1:]
print('recording: %d IMU rows per unit, %d + %d ranges' %
      (len(ua), len(rec['uwb_upper_arm']), len(rec['uwb_forearm'])))
c = Checks()
ROUND4 = 5e-5 + 1e-12  # %.4f
ROUND2 = 5e-3 + 1e-12  # %.2f
SAME = 1e-9            # the same arithmetic in the same order


def rmse_cm(run_out):
    """Per-axis RMSE [cm] of both units against the reference (at the same times here)."""
    out = {}
    for unit, p, cols in (('upper_arm', run_out['p_ua_m'], slice(1, 4)),
                          ('forearm', run_out['p_fa_m'], slice(8, 11))):
        r = np.column_stack([np.interp(run_out['t_s'], ref[:, 0], ref[:, k])
                             for k in range(cols.start, cols.stop)])
        out[unit] = 100 * np.sqrt(np.mean((p - r) ** 2, axis=0))
    return out


METHODS = ['imu_euler', 'imu_rk4', 'uwb', 'imu_uwb', 'imu_uwb_literal', 'imu_uwb_corrected', 'best']
runs = {m: bracelet.run_arm(rec, m) for m in METHODS}

# ---- host-sim's printed numbers against numpy's RMSE of run_arm
js = os.path.join(work, 'eval-fusion.json')
run([host_sim, 'eval-fusion', rec_dir, '--json', js])
rows = json.load(open(js))
for m in ['best', 'imu_rk4', 'uwb']:
    mine = rmse_cm(runs[m])
    for unit in ['upper_arm', 'forearm']:
        theirs = [next(r['rmse_cm'] for r in rows if r['method'] == m and r['unit'] == unit and
                       r['axis'] == ax) for ax in 'xyz']
        c.close('%s %s RMSE [cm]: eval-fusion --json vs numpy on run_arm' % (m, unit), mine[unit],
                theirs, ROUND4)
for m in ['imu_euler', 'imu_uwb', 'imu_uwb_literal', 'imu_uwb_corrected']:
    out = run([host_sim, 'eval-arm', rec_dir, '--method', m])
    mine = rmse_cm(runs[m])
    for unit in ['upper_arm', 'forearm']:
        line = re.search(r'^\s*%s\s+(\S+)\s+(\S+)\s+(\S+)\s*$' % unit, out, re.M)
        c.close('%s %s RMSE [cm]: eval-arm vs numpy on run_arm' % (m, unit), mine[unit],
                [float(v) for v in line.groups()], ROUND2)

# ---- the classes, sample by sample, as host-sim's glue drives the kernels: a 2 s still start and
# the sensor frames taken for the segment frames (the mountings from the still start are
# calibration_pose.hpp's, not driven here)
dt = ua[1, 0] - ua[0, 0]
STILL = 2.0
runs = {m: bracelet.run_arm(rec, m, still_s=STILL, mount_calibration=False) for m in METHODS}


def start_mean(rows, cols, window):
    """imu_start_mean: the rows within `window` of the first, summed in order."""
    s, n = np.zeros(3), 0
    for r in rows:
        if r[0] - rows[0, 0] > window and n > 0:
            break
        s = s + r[cols]
        n += 1
    return s / max(n, 1)


GYR, ACC, MAG = slice(1, 4), slice(4, 7), slice(7, 10)
w = max(STILL, dt)
q_ua = bracelet.quat_from_acc_mag(start_mean(ua, ACC, w), start_mean(ua, MAG, w))
q_fa = bracelet.quat_from_acc_mag(start_mean(fa, ACC, w), start_mean(fa, MAG, w))
b_ua, b_fa = start_mean(ua, GYR, STILL), start_mean(fa, GYR, STILL)
pose0 = bracelet.arm_forward(arm, q_ua, q_fa)


def compare(name, p_ua, p_fa, q=None):
    c.close(name + ': upper-arm unit vs run_arm', p_ua, runs[name]['p_ua_m'], SAME)
    c.close(name + ': forearm unit vs run_arm', p_fa, runs[name]['p_fa_m'], SAME)
    if q is not None:
        c.close(name + ': orientations vs run_arm', q,
                np.hstack([runs[name]['q_nav_ua'], runs[name]['q_nav_fa']]), SAME)


# imu_euler, imu_rk4: ArmImuOnly
for name, integration in (('imu_euler', 'euler'), ('imu_rk4', 'rk4')):
    f = bracelet.ArmImuOnly(arm, sample_period_s=dt, integration=integration,
                            gyr_bias_ua_rad_s=b_ua, gyr_bias_fa_rad_s=b_fa)
    f.reset(q_ua, q_fa)
    P_ua, P_fa, Q = [], [], []
    for i in range(len(ua)):
        if i > 0:
            f.step(ua[i, 1:], fa[i, 1:])
        p = f.pose()
        P_ua.append(p['unit_ua'])
        P_fa.append(p['unit_fa'])
        Q.append(np.hstack([f.q_nav_ua, f.q_nav_fa]))
    compare(name, P_ua, P_fa, Q)


def uwb_fixes(ranges, p0):
    """UwbPaperEkf over the rounds (ranges within 50 ms of a round's first, one per anchor)."""
    ekf = bracelet.UwbPaperEkf(anchors)
    ekf.reset(p0)
    out, i = [], 0
    while i < len(ranges):
        t0, r, have, t_last = ranges[i, 0], [0.0] * len(ids), [False] * len(ids), ranges[i, 0]
        while i < len(ranges) and ranges[i, 0] - t0 < 0.05:
            k = ids.index(ranges[i, 1])
            if have[k]:
                break
            have[k], r[k], t_last = True, ranges[i, 2], ranges[i, 0]
            i += 1
        if ekf.update_round(r, have) > 0:
            out.append((t_last, ekf.p_nav_m.copy()))
    return out


fix_ua = uwb_fixes(rec['uwb_upper_arm'], pose0['tag_ua'])
fix_fa = uwb_fixes(rec['uwb_forearm'], pose0['tag_fa'])
c.true('UwbPaperEkf: %d + %d fixes' % (len(fix_ua), len(fix_fa)),
       len(fix_ua) > 500 and len(fix_fa) > 500)

class Latest:
    """The newest fix at or before each tick's time (None when none arrived since the last)."""

    def __init__(self, fixes):
        self.fixes, self.j = fixes, 0

    def at(self, t):
        z = None
        while self.j < len(self.fixes) and self.fixes[self.j][0] <= t + 1e-9:
            z = self.fixes[self.j][1]
            self.j += 1
        return z


# uwb: the latest fix held at each tick
P_ua, P_fa, lu, lf = [], [], Latest(fix_ua), Latest(fix_fa)
cu, cf = pose0['unit_ua'], pose0['unit_fa']
for i in range(len(ua)):
    zu, zf = lu.at(ua[i, 0]), lf.at(ua[i, 0])
    cu, cf = (cu if zu is None else zu), (cf if zf is None else zf)
    P_ua.append(cu)
    P_fa.append(cf)
compare('uwb', P_ua, P_fa)

# imu_uwb, imu_uwb_corrected: ImuUwbArm with the fixes of each tick
for name, fixes in (('imu_uwb', 'paper'), ('imu_uwb_literal', 'literal'),
                    ('imu_uwb_corrected', 'corrected')):
    f = bracelet.ImuUwbArm(arm, sample_period_s=dt, fixes=fixes, gyr_bias_ua_rad_s=b_ua,
                           gyr_bias_fa_rad_s=b_fa)
    f.reset(pose0['unit_ua'], q_ua, pose0['unit_fa'], q_fa)
    P_ua, P_fa, Q, lu, lf = [], [], [], Latest(fix_ua), Latest(fix_fa)
    for i in range(len(ua)):
        if i > 0:
            f.step(ua[i, 1:], fa[i, 1:], lu.at(ua[i, 0]), lf.at(ua[i, 0]))
        P_ua.append(f.p_ua_m)
        P_fa.append(f.p_fa_m)
        Q.append(np.hstack([f.q_nav_ua, f.q_nav_fa]))
    compare(name, P_ua, P_fa, Q)

# best: ArmFusion, every range at the first tick at or after its time stamp, with its age
events = sorted([(r[0], 0, 'upper_arm', ids.index(r[1]), r[2]) for r in rec['uwb_upper_arm']] +
                [(r[0], 1, 'forearm', ids.index(r[1]), r[2]) for r in rec['uwb_forearm']],
                key=lambda e: (e[0], e[1]))
f = bracelet.ArmFusion(arm, anchors, sample_period_s=dt)
f.reset(q_ua, q_fa, b_ua, b_fa, start_mean(ua, MAG, w), ua[0, GYR], fa[0, GYR])
P_ua, P_fa, j = [], [], 0
for i in range(len(ua)):
    t = ua[i, 0]
    if i > 0:
        f.propagate(ua[i, GYR], fa[i, GYR])
    f.update_accelerometer('upper_arm', ua[i, ACC])
    f.update_accelerometer('forearm', fa[i, ACC])
    f.update_magnetometer('upper_arm', ua[i, MAG])
    f.update_magnetometer('forearm', fa[i, MAG])
    f.update_elbow()
    while j < len(events) and events[j][0] <= t + 1e-9:
        te, _, tag, k, r = events[j]
        f.update_range(tag, k, r, max(0.0, t - te))
        j += 1
    p = f.pose()
    P_ua.append(p['unit_ua'])
    P_fa.append(p['unit_fa'])
compare('best', P_ua, P_fa)
n = f.counters()
c.true('best: ranges applied %d, numerical faults %d' % (n['ranges_applied'], n['numerical_faults']),
       n['ranges_applied'] > 4000 and n['numerical_faults'] == 0)
c.finish()
