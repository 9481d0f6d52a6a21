"""Shared by the tests of the Python module: running host-sim, skipping, comparing with a stated
tolerance (the largest difference is printed, so the log shows how close the two were)."""
import subprocess
import sys

SKIP = 77  # CTest SKIP_RETURN_CODE of these cases


def skip(why):
    print('skipped: ' + why)
    sys.exit(SKIP)


def run(cmd, **kw):
    """Runs a command; its stdout, or exit 1 with its output when it fails."""
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        print('FAILED: ' + ' '.join(map(str, cmd)) + '\n' + p.stdout + p.stderr)
        sys.exit(1)
    return p.stdout


class Checks:
    """Counts comparisons; each prints its largest difference against its tolerance."""

    def __init__(self):
        self.failed = 0
        self.count = 0

    def close(self, what, a, b, tol):
        import numpy as np
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        self.count += 1
        if a.shape != b.shape:
            print('FAIL %s: shapes %s and %s' % (what, a.shape, b.shape))
            self.failed += 1
            return
        d = float(np.max(np.abs(a - b))) if a.size else 0.0
        ok = d <= tol and bool(np.isfinite(a).all() and np.isfinite(b).all())
        print('%s %s: max |difference| %.3g (tolerance %.3g, %d values)' %
              ('ok  ' if ok else 'FAIL', what, d, tol, a.size))
        if not ok:
            self.failed += 1

    def true(self, what, cond):
        self.count += 1
        print('%s %s' % ('ok  ' if cond else 'FAIL', what))
        if not cond:
            self.failed += 1

    def finish(self):
        print('%d of %d checks passed' % (self.count - self.failed, self.count))
        sys.exit(1 if self.failed else 0)
