"""`host-sim view` in a real browser: a page written from a run folder is loaded by headless
Chromium (file://, no network), must log no console error, must report what it drew (its status
block, read with --dump-dom in the run that takes the screenshot) and must show it: in a
screenshot the canvas is not uniform, the anchors, the estimate's units, the shoulder and the
reference ghost have their colours where the page says it drew them, and the error plot has its
three axis colours; opened playing, its frame moves on. A page whose script is broken must fail
the same checks. Exit 77 (skipped) without Chromium.
Usage: test_view_browser.py HOST_SIM CHROMIUM WORK_DIR arm|tag"""
import html
import json
import math
import os
import re
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
from png import read_png  # noqa: E402

host_sim, chromium, work, mode = sys.argv[1:5]
if not os.path.exists(chromium):
    print('skipped: %s not found (toolchain/setup.sh --browser installs Chromium)' % chromium)
    sys.exit(77)
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
failed = []


def check(what, cond):
    print('%s %s' % ('ok  ' if cond else 'FAIL', what))
    if not cond:
        failed.append(what)


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        print('FAILED: %s\n%s%s' % (' '.join(cmd), p.stdout, p.stderr))
        sys.exit(1)
    return p.stdout


def write_csv(path, header, rows):
    with open(path, 'w') as f:
        f.write(header + '\n')
        for r in rows:
            f.write(','.join('' if v is None else '%.6f' % v for v in r) + '\n')


# ---- a run folder and its recording
rec, out = os.path.join(work, 'rec'), os.path.join(work, 'out')
os.makedirs(out)
if mode == 'arm':
    # A simulated recording (its reference, anchors, arm.json) and an estimate off the reference
    # units by (4, -2, 1) cm (upper arm) and (10, -3, 5) cm (forearm), as a run-recording
    # estimate.csv.
    run([host_sim, 'simulate', '--motion', '3', '--profile', 'paper', '--seed', '2', '--out', rec])
    ref = [[float(v) for v in l.split(',')] for l in open(os.path.join(rec, 'reference.csv'))
           .read().splitlines()[1:]]
    write_csv(os.path.join(out, 'estimate.csv'), 't_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z',
              [[r[0], r[1] + 0.04, r[2] - 0.02, r[3] + 0.01, r[8] + 0.10, r[9] - 0.03,
                r[10] + 0.05] for r in ref])
    n_anchors, at = 4, '20'
else:
    # A tag walking a circle in a 5-anchor room, UNIX time stamps as a real recording has; the
    # estimate 50 Hz, off by (0.5, 0.1 sin t, -0.05) m, starting 1 s late (empty rows before).
    os.makedirs(rec)
    ids = [7475, 9524, 10548, 15155, 20276]
    pos = [(0, 0, 0), (4.6, 0.2, 0.1), (4.4, 4.1, 2.6), (0.1, 4.3, 2.5), (2.3, -0.4, 2.8)]
    write_csv(os.path.join(rec, 'anchors.csv'), 'id,x_m,y_m,z_m',
              [[i] + list(p) for i, p in zip(ids, pos)])
    t0 = 1664959676.5

    def path(t):
        a = 0.3 * t
        return [2.3 + 1.5 * math.cos(a), 2.0 + 1.5 * math.sin(a), 1.1]
    write_csv(os.path.join(rec, 'reference.csv'), 't_s,x_m,y_m,z_m',
              [[t0 + k * 0.02] + path(k * 0.02) for k in range(1500)])
    rows = []
    for k in range(1500):
        t = k * 0.02
        if t < 1.0:
            rows.append([t0 + t] + [None] * 7)
            continue
        p, yaw = path(t), 0.3 * t + math.pi / 2
        rows.append([t0 + t, p[0] + 0.5, p[1] + 0.1 * math.sin(t), p[2] - 0.05, math.cos(yaw / 2), 0,
                     0, math.sin(yaw / 2)])
    write_csv(os.path.join(out, 'estimate.csv'), 't_s,x,y,z,qw,qx,qy,qz', rows)
    n_anchors, at = 5, '12'

page = os.path.join(work, 'view.html')
said = run([host_sim, 'view', out, '--recording', rec, '--out', page])
print(said.strip())
size = os.path.getsize(page)
text = open(page).read()
check('page written, %d bytes (under 400 kB)' % size, 0 < size < 400_000)
check('self-contained: no http(s) address, no external script, style or image',
      not re.search(r'https?:|<script[^>]*\bsrc=|<link\b|<img\b|url\(', text))


def chromium_run(url, extra):
    profile = os.path.join(work, 'profile-%d' % len(os.listdir(work)))
    cmd = [chromium, '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic',
           '--no-first-run', '--disable-background-networking', '--disable-component-update',
           '--disable-sync', '--user-data-dir=' + profile, '--window-size=1000,900',
           '--force-device-scale-factor=1', '--hide-scrollbars', '--enable-logging=stderr',
           '--v=0'] + extra + [url]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=90)
    return p.stdout, p.stderr


def console_errors(stderr):
    return [l for l in stderr.splitlines() if 'CONSOLE' in l or 'Uncaught' in l]


def status_of(dom):
    m = re.search(r'<pre id="bracelet-status"[^>]*>(.*?)</pre>', dom, re.S)
    if not m or not m.group(1).strip():
        return None
    return json.loads(html.unescape(m.group(1)))


def error_log(dom):
    m = re.search(r'<pre id="bracelet-error-log"[^>]*>(.*?)</pre>', dom, re.S)
    return html.unescape(m.group(1)).strip() if m else ''


def check_view(hash_, all_anchors):
    """One load of the page: its DOM after the script ran (--dump-dom) and a screenshot of it."""
    print('-- %s' % hash_)
    shot = os.path.join(work, 'shot-%s.png' % re.sub(r'\W', '_', hash_))
    dom, err = chromium_run('file://' + page + hash_, ['--dump-dom', '--screenshot=' + shot])
    st = status_of(dom)
    check('the page reports what it drew (status block)', st is not None)
    if st is None:
        print(dom[-2000:] + err[-2000:])
        return
    check('no console message or uncaught error (%s)' % console_errors(err)[:3],
          not console_errors(err))
    check('no error in the page\'s error log', st['errors'] == 0 and error_log(dom) == '')
    check('opened at %s: frame %d, t %.2f s' % (hash_, st['frame'], st['t_s']),
          abs(st['t_s'] - float(at)) < 0.05)
    cv, pl = st['canvas'], st['plot']

    def on_canvas(p):
        return p is not None and 6 <= p[0] <= cv['width'] - 6 and 6 <= p[1] <= cv['height'] - 6

    shown = [a for a in st['anchors'] if on_canvas(a)]
    check('%d of %d anchors on the canvas' % (len(shown), n_anchors),
          len(st['anchors']) == n_anchors and (not all_anchors or len(shown) == n_anchors))
    check('the estimate\'s %d unit(s) drawn on the canvas' % len(st['units']),
          len(st['units']) == (2 if mode == 'arm' else 1) and all(map(on_canvas, st['units'])))
    check('the reference ghost drawn on the canvas',
          len(st['ghost']) == len(st['units']) and all(map(on_canvas, st['ghost'])))

    img = read_png(shot)
    check('screenshot %dx%d' % (img.width, img.height), (img.width, img.height) == (1000, 900))
    colours = set()
    for y in range(int(cv['top']), int(cv['top'] + cv['height']), 3):
        for x in range(int(cv['left']), int(cv['left'] + cv['width']), 3):
            colours.add(img.pixel(x, y))
    check('the scene canvas is not uniform: %d colours in a 1-in-9 sample' % len(colours),
          len(colours) > 30)

    def colour_at(what, p, hexcol, others=()):
        """The pixel at a drawn marker's centre has its colour, unless another covers it."""
        if any(o is not None and math.dist(p, o) < 12 for o in others):
            print('     %s: covered by another marker, not checked' % what)
            return
        x, y = int(round(cv['left'] + p[0] - 0.5)), int(round(cv['top'] + p[1] - 0.5))
        c = img.pixel(x, y)
        check('%s at (%d, %d): %s, expected %s' % (what, x, y, '#%02x%02x%02x' % c, hexcol),
              near(c, hexcol))

    markers = st['units'] + [st['shoulder']]
    for i, a in enumerate(st['anchors']):
        if on_canvas(a):
            colour_at('anchor %d' % i, a, '#c08000', markers)
    for i, u in enumerate(st['units']):
        colour_at('unit %d' % i, u, ['#1f5fbf', '#e8710a'][i], st['anchors'])
    if mode == 'arm':
        colour_at('shoulder', st['shoulder'], '#303030', st['anchors'] + st['units'])
    for i, g in enumerate(st['ghost']):
        colour_at('reference unit %d' % i, g, '#a8a8a8', st['anchors'] + st['units'])

    # The curves are antialiased: a pixel counts for an axis when that axis colour's own channel
    # dominates (red for x, green for y, blue for z), as it does for the line and its blend with
    # the white behind it.
    counts = [0, 0, 0]
    for y in range(int(pl['top']), int(pl['top'] + pl['height'])):
        for x in range(int(pl['left']), int(pl['left'] + pl['width'])):
            r, g, b = img.pixel(x, y)
            counts[0] += r - max(g, b) > 60
            counts[1] += g - max(r, b) > 40
            counts[2] += b - max(r, g) > 25 and b > 150
    check('error plot: x, y, z curves drawn (%d, %d, %d pixels of their colours)' % tuple(counts),
          min(counts) > 300)


def near(c, hexcol, tol=10):
    want = tuple(int(hexcol[i:i + 2], 16) for i in (1, 3, 5))
    return all(abs(a - b) <= tol for a, b in zip(c, want))


# Arm mode opens framing the arm (anchors may be off the canvas); its room view frames them all.
check_view('#t=' + at, mode == 'tag')
if mode == 'arm':
    check_view('#t=%s&view=room' % at, True)

# Playing: opened with #play=1 the frame moves on with the browser's (virtual) time, at 1x
# about 2 s in 2 s.
dom, err = chromium_run('file://' + page + '#t=%s&play=1' % at, ['--dump-dom',
                                                                  '--virtual-time-budget=2000'])
st = status_of(dom)
button = re.search(r'<button id="bracelet-play"[^>]*>(\w+)</button>', dom)
check('playing from %s s: at %.2f s after 2 s of virtual time, the button says %s' %
      (at, st['t_s'] if st else -1, button.group(1) if button else '?'),
      st is not None and 1.0 < st['t_s'] - float(at) < 3.0 and button and
      button.group(1) == 'Pause')

# The same checks must catch a broken page: a syntax error in the script.
broken = os.path.join(work, 'broken.html')
open(broken, 'w').write(text.replace('(function () {', '(function () {{', 1))
dom, err = chromium_run('file://' + broken, ['--dump-dom'])
check('a broken page is caught: no status block, console says %s' %
      (console_errors(err)[:1] or 'nothing'), status_of(dom) is None and console_errors(err))

print('%d checks failed' % len(failed) if failed else 'all checks passed')
sys.exit(1 if failed else 0)
