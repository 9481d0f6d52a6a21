"""Runs every ```sh block of the "Examples" section of python/README.md, as written, from the
repository root; only `build/` is replaced by this build's folder and the interpreter CMake
found comes first on PATH (as `python3`); TMPDIR is a folder of this test's. A block that reads
../shared/data is skipped when that folder is absent. Usage: test_readme.py README SOURCE_DIR BUILD_DIR PYTHON"""
import os
import re
import shutil
import subprocess
import sys

readme, src, build, python = sys.argv[1:5]
shared = os.path.join(src, '..', 'shared', 'data')
text = open(readme).read()
section = text.split('## Examples', 1)[1].split('\n## ', 1)[0]
blocks = re.findall(r'```sh\n(.*?)```', section, re.S)
if not blocks:
    print('FAIL: no ```sh block in the Examples section of ' + readme)
    sys.exit(1)
env = dict(os.environ)
env['PATH'] = os.path.dirname(python) + os.pathsep + env['PATH']
# The examples' temporary folders (mktemp) go under this test's own folder, removed first.
tmp = os.path.join(build, 'tests', 'python', 'readme-tmp')
shutil.rmtree(tmp, ignore_errors=True)
os.makedirs(tmp)
env['TMPDIR'] = tmp
failed = 0
for i, block in enumerate(blocks, 1):
    if '../shared/data' in block and not os.path.isdir(shared):
        print('skipped example %d: %s not found' % (i, shared))
        continue
    cmd = re.sub(r'(?<![\w./-])build/', build.rstrip('/') + '/', block)
    p = subprocess.run(['bash', '-euo', 'pipefail', '-c', cmd], cwd=src, env=env,
                       capture_output=True, text=True, timeout=120)
    ok = p.returncode == 0 and p.stdout.strip() != ''
    print('%s example %d (%d lines): %s' % ('ok  ' if ok else 'FAIL', i, block.count('\n'),
                                           p.stdout.strip().splitlines()[-1] if p.stdout.strip()
                                           else '(no output)'))
    if not ok:
        print(p.stdout + p.stderr)
        failed += 1
print('%d of %d examples ran' % (len(blocks) - failed, len(blocks)))
sys.exit(1 if failed else 0)
