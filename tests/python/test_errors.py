"""Bad input to the Python module raises ValueError (RuntimeError for a file) naming what is
wrong. Usage: test_errors.py RECORDING_WORK_DIR"""
import sys

import numpy as np

import bracelet
from common import Checks

c = Checks()


def raises(what, exc, text, fn):
    try:
        fn()
    except exc as e:
        c.true('%s: %s(%s)' % (what, exc.__name__, e), text in str(e))
        return
    except Exception as e:  # noqa: BLE001 - the wrong kind is a failure too
        c.true('%s: raised %s(%s), expected %s' % (what, type(e).__name__, e, exc.__name__), False)
        return
    c.true('%s: did not raise' % what, False)


z3 = np.zeros((5, 3))
raises('Madgwick integration', ValueError, "integration 'rk5'",
       lambda: bracelet.Madgwick(integration='rk5'))
raises('Madgwick period', ValueError, 'sample_period_s', lambda: bracelet.Madgwick(-1.0))
raises('update_batch columns', ValueError, 'acc_m_s2: expected 3 columns',
       lambda: bracelet.Madgwick().update_batch(z3, np.zeros((5, 2)), z3))
raises('update_batch rows', ValueError, 'same number of rows',
       lambda: bracelet.Madgwick().update_batch(z3, np.zeros((4, 3)), z3))
raises('OrientEskf setting', ValueError, "unknown name 'acc_noise'",
       lambda: bracelet.OrientEskf(settings={'acc_noise': 1.0}))
raises('orient filter', ValueError, "filter 'vqf'",
       lambda: bracelet.orient(z3, z3, z3, 100.0, filter='vqf'))
raises('orient with no usable sample', ValueError, 'no sample with a usable accelerometer',
       lambda: bracelet.orient(z3, z3, z3, 100.0))
raises('UwbRobustEkf anchors', ValueError, '2 anchors, this filter takes 3 to 8',
       lambda: bracelet.UwbRobustEkf(np.zeros((2, 3))))
raises('UwbRobustEkf setting', ValueError, "unknown setting 'sigma'",
       lambda: bracelet.UwbRobustEkf(np.eye(3), settings={'sigma': 1.0}))
raises('UwbRobustEkf anchor index', ValueError, 'anchor 3: not an index 0..2',
       lambda: bracelet.UwbRobustEkf(np.eye(3)).step(0.1, 3, 1.0))
raises('UwbPaperEkf round', ValueError, 'one entry per anchor',
       lambda: bracelet.UwbPaperEkf(np.eye(3)).update_round([1.0], [True]))
raises('arm key', ValueError, "unknown key 'upper_arm_len'",
       lambda: bracelet.arm_forward({'upper_arm_len': [0.3]}, [1, 0, 0, 0], [1, 0, 0, 0]))
raises('ArmFusion setting', ValueError, "unknown setting 'girdel'",
       lambda: bracelet.ArmFusion(bracelet.default_arm(), np.eye(4, 3), settings={'girdel': 1}))
raises('ArmFusion switch', ValueError, 'girdle: a switch takes 0 or 1',
       lambda: bracelet.ArmFusion(bracelet.default_arm(), np.eye(4, 3), settings={'girdle': 2}))
raises('ArmFusion segment', ValueError, "segment 'hand'",
       lambda: bracelet.ArmFusion(bracelet.default_arm(), np.eye(4, 3))
       .update_accelerometer('hand', [0, 0, 9.81]))
raises('read_recording of a missing folder', RuntimeError, '/nonexistent/anchors.csv',
       lambda: bracelet.read_recording('/nonexistent'))

rec = bracelet.read_recording(sys.argv[1])
bad = dict(rec)
bad['imu_forearm'] = rec['imu_forearm'].copy()
bad['imu_forearm'][12, 0] = bad['imu_forearm'][11, 0]
raises('run_arm time order', ValueError, 'imu_forearm[12]: t_s does not increase',
       lambda: bracelet.run_arm(bad, 'imu_rk4'))
bad = dict(rec)
bad['uwb_upper_arm'] = rec['uwb_upper_arm'].copy()
bad['uwb_upper_arm'][3, 1] = 99
raises('run_arm anchor id', ValueError, 'uwb_upper_arm[3]: anchor is not an id of anchors',
       lambda: bracelet.run_arm(bad, 'best'))
raises('run_arm method', ValueError, "method 'imu'", lambda: bracelet.run_arm(rec, 'imu'))
raises('run_arm settings for imu_rk4', ValueError, 'only best takes them',
       lambda: bracelet.run_arm(rec, 'imu_rk4', settings={'girdle': 1}))
raises('run_arm without imu_forearm', ValueError, "no 'imu_forearm'",
       lambda: bracelet.run_arm({k: v for k, v in rec.items() if k != 'imu_forearm'}, 'uwb'))
c.finish()
