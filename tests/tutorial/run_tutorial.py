#!/usr/bin/env python3
"""Runs docs/tutorial.md: every ```sh and ```python block, in order, as a new user would (ctest
`tutorial`).

The scratch folder looks like the checkout the tutorial is written for: `build` links to the
build under test, `examples` and `scripts` to the source tree's. Nothing of the build is put on
any path beforehand: the tutorial's own `export PATH=... PYTHONPATH=...` has to do it.

- ```sh blocks run one after the other with `bash -euo pipefail`; the environment and working
  folder that one block leaves are those of the next (a `cd` or `export` carries over), as in
  one shell. A block fails on a non-zero exit.
- ```python blocks run in this process, in one shared namespace (as typed into one interpreter),
  in the shell's current folder and environment; PYTHONPATH as the tutorial exported it is put
  on sys.path. A block fails on an exception.
- Annotations, an HTML comment on the line just before a fence:
  `<!-- tutorial: exit N -->`: the block's last command must exit with N (the ones before it must
  succeed), and each comment line `# mpm: error: ...` in the block must appear in its stderr.
  `<!-- tutorial: setup ... -->`: not run (apt and the full build); the scripts it names must
  exist, and the build under test must hold what it builds (bin/mpm, python/mpmplan).
- `# -> FILE ...` in a block (a line or a trailing comment): each FILE (glob patterns allowed)
  must exist and be non-empty after the block.
- Any other fence (```yaml, ```text, a bare ```) is an error: everything the page shows runs.

Usage: run_tutorial.py --source SRC --build BUILD [--keep]
"""
import argparse
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
import traceback

FENCE = re.compile(r"^```(.*)$")
ANNOTATION = re.compile(r"^<!--\s*tutorial:\s*(.*?)\s*-->\s*$")
PRODUCES = re.compile(r"#\s*->\s*(.+)$")
EXPECTED_ERROR = re.compile(r"^\s*#\s*(mpm: error: .*\S)\s*$")
# Variables of bash itself, not of the tutorial's state.
SHELL_OWN = {"_", "SHLVL", "PWD", "OLDPWD", "MPM_TUTORIAL_STATE", "BASH_EXECUTION_STRING"}


class Block:
    def __init__(self, lang, text, line, annotation):
        self.lang, self.text, self.line, self.annotation = lang, text, line, annotation

    def name(self):
        return f"docs/tutorial.md:{self.line} ({self.lang} block)"

    def produces(self):
        files = []
        for line in self.text.splitlines():
            m = PRODUCES.search(line)
            if m:
                files += [f for f in re.split(r"[\s,]+", m.group(1).strip()) if f]
        return files

    def expected_exit(self):
        m = re.match(r"exit\s+(\d+)$", self.annotation or "")
        return int(m.group(1)) if m else None

    def is_setup(self):
        return (self.annotation or "").startswith("setup")


def parse(path):
    """The fenced blocks of the page, with the annotation just before each."""
    lines = open(path, encoding="utf-8").read().splitlines()
    blocks, i, pending = [], 0, None
    while i < len(lines):
        m_ann = ANNOTATION.match(lines[i])
        m_fence = FENCE.match(lines[i])
        if m_ann:
            pending = (m_ann.group(1), i + 1)
        elif m_fence:
            lang, start = m_fence.group(1).strip(), i + 1
            body = []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            if i == len(lines):
                fail(f"docs/tutorial.md:{start}: fence never closed")
            annotation = None
            if pending is not None:
                if pending[1] != start - 1:
                    fail(f"docs/tutorial.md:{pending[1]}: annotation not directly before a fence")
                annotation = pending[0]
                pending = None
            blocks.append(Block(lang, "\n".join(body) + "\n", start, annotation))
        elif lines[i].strip() and pending is not None:
            fail(f"docs/tutorial.md:{pending[1]}: annotation not directly before a fence")
        i += 1
    if pending is not None:
        fail(f"docs/tutorial.md:{pending[1]}: annotation at the end of the page")
    return blocks


def fail(message):
    print(f"FAIL: {message}", file=sys.stderr, flush=True)
    sys.exit(1)


def tail(text, n=40):
    lines = text.rstrip("\n").splitlines()
    return "\n".join(lines[-n:])


def check_produced(block, cwd):
    for pattern in block.produces():
        matches = [p for p in glob.glob(os.path.join(cwd, pattern)) if os.path.isfile(p)]
        if not matches:
            fail(f"{block.name()}: says it writes {pattern}, which does not exist (in {cwd})")
        empty = [os.path.relpath(p, cwd) for p in matches if os.path.getsize(p) == 0]
        if empty:
            fail(f"{block.name()}: wrote {', '.join(empty)}, but empty")


def run_setup(block, source, build):
    named = re.findall(r"\bscripts/[\w.-]+", block.text)
    if not named:
        fail(f"{block.name()}: a setup block names no script")
    for script in named:
        if not os.path.isfile(os.path.join(source, script)):
            fail(f"{block.name()}: names {script}, which is not in {source}")
    for built in ("bin/mpm", "python/mpmplan/__init__.py"):
        if not os.path.exists(os.path.join(build, built)):
            fail(f"{block.name()}: the build under test has no {built}")
    print(f"-- {block.name()}: setup, not run ({', '.join(named)} exist; the build under test has bin/mpm and python/mpmplan)")


def run_sh(block, state, tmp):
    """Runs one sh block in the shell state {cwd, env}; returns the new state."""
    state_dir = tempfile.mkdtemp(dir=tmp, prefix="state-")
    script = os.path.join(state_dir, "block.sh")
    expected = block.expected_exit()
    text = block.text
    if expected is not None:
        # Every command but the last must succeed; the last one is the failure shown.
        lines = text.splitlines()
        commands = [i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
        if not commands:
            fail(f"{block.name()}: no command")
        last = commands[-1]
        text = "\n".join(lines[:last] + ["set +e"] + lines[last:]) + "\n"
    with open(script, "w") as f:
        f.write(text)
    # The trap saves the environment and folder the block leaves (also when it fails).
    wrapper = (
        'trap \'rc=$?; env -0 > "$MPM_TUTORIAL_STATE/env"; pwd > "$MPM_TUTORIAL_STATE/cwd"; exit $rc\' EXIT\n'
        "set -euo pipefail\n"
        f". {shlex.quote(script)}\n")
    env = dict(state["env"], MPM_TUTORIAL_STATE=state_dir)
    t0 = time.monotonic()
    p = subprocess.run(["/bin/bash", "-c", wrapper], cwd=state["cwd"], env=env, capture_output=True,
                       text=True, timeout=300)
    seconds = time.monotonic() - t0
    if expected is None and p.returncode != 0:
        fail(f"{block.name()}: exit code {p.returncode}\n--- block:\n{block.text}--- stdout:\n{tail(p.stdout)}\n"
             f"--- stderr:\n{tail(p.stderr)}")
    if expected is not None:
        if p.returncode != expected:
            fail(f"{block.name()}: expected exit code {expected}, got {p.returncode}\n--- stderr:\n{tail(p.stderr)}")
        messages = [m.group(1) for m in map(EXPECTED_ERROR.match, block.text.splitlines()) if m]
        if not messages:
            fail(f"{block.name()}: an expected failure must show its message as '# mpm: error: ...'")
        for message in messages:
            if message not in p.stderr:
                fail(f"{block.name()}: stderr does not contain the message the page shows:\n  {message}\n"
                     f"--- stderr:\n{tail(p.stderr)}")
    elif "mpm: error:" in p.stderr:
        fail(f"{block.name()}: exit 0 but an error on stderr:\n{tail(p.stderr)}")
    with open(os.path.join(state_dir, "env"), "rb") as f:
        pairs = [item.split(b"=", 1) for item in f.read().split(b"\0") if b"=" in item]
    new_env = {k.decode(): v.decode() for k, v in pairs if k.decode() not in SHELL_OWN}
    with open(os.path.join(state_dir, "cwd")) as f:
        new_cwd = f.read().strip()
    shutil.rmtree(state_dir)
    state = {"env": new_env, "cwd": new_cwd}
    check_produced(block, new_cwd)
    what = f"exit {p.returncode} as expected" if expected is not None else "ok"
    print(f"-- {block.name()}: {what}, {seconds:.1f} s")
    shown = tail(p.stdout if expected is None else p.stderr, 12)
    if shown:
        print("   " + shown.replace("\n", "\n   "))
    return state


def run_python(block, state, namespace):
    """Runs one python block in the shared namespace, in the shell's folder and environment."""
    os.chdir(state["cwd"])
    os.environ.clear()
    os.environ.update(state["env"])
    for entry in reversed(state["env"].get("PYTHONPATH", "").split(os.pathsep)):
        if entry and entry not in sys.path:
            sys.path.insert(0, entry)
    t0 = time.monotonic()
    try:
        exec(compile(block.text, block.name(), "exec"), namespace)
    except BaseException:
        fail(f"{block.name()}: raised\n--- block:\n{block.text}--- traceback:\n{traceback.format_exc()}")
    check_produced(block, state["cwd"])
    print(f"-- {block.name()}: ok, {time.monotonic() - t0:.1f} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", required=True, help="the source tree (docs/tutorial.md, examples/)")
    ap.add_argument("--build", required=True, help="the build under test (bin/mpm, python/mpmplan)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch folder (its path is printed)")
    a = ap.parse_args()
    source, build = os.path.abspath(a.source), os.path.abspath(a.build)
    t_start = time.monotonic()

    blocks = parse(os.path.join(source, "docs", "tutorial.md"))
    bad = [b for b in blocks if b.lang not in ("sh", "python")]
    if bad:
        fail("every block of the tutorial must run: " + ", ".join(f"line {b.line} ('```{b.lang}')" for b in bad))
    for b in blocks:
        if b.annotation is not None and not b.is_setup() and b.expected_exit() is None:
            fail(f"{b.name()}: unknown annotation '{b.annotation}'")
        if b.lang == "python" and b.annotation is not None:
            fail(f"{b.name()}: python blocks take no annotation (they assert what they show)")
    n_sh = sum(b.lang == "sh" and not b.is_setup() for b in blocks)
    n_py = sum(b.lang == "python" for b in blocks)
    if n_sh < 10 or n_py < 5:
        fail(f"the tutorial has only {n_sh} runnable sh and {n_py} python blocks")
    setup = [b for b in blocks if b.is_setup()]
    if len(setup) != 1 or blocks[0] is not setup[0]:
        fail("exactly one setup block (install and build), the page's first block")

    tmp = tempfile.mkdtemp(prefix="mpm-tutorial-")
    work = os.path.join(tmp, "checkout")
    os.mkdir(work)
    os.symlink(build, os.path.join(work, "build"))
    for name in ("examples", "scripts"):
        os.symlink(os.path.join(source, name), os.path.join(work, name))
    # A new user's environment: nothing of this build on any path.
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "MPM_CLI", "MPM_SOURCE_DIR", "MPM_BINARY_DIR")}
    state = {"env": env, "cwd": work}
    namespace = {"__name__": "__tutorial__"}
    print(f"tutorial: {len(blocks)} blocks ({n_sh} sh, {n_py} python, 1 setup) in {work}")
    try:
        for block in blocks:
            if block.is_setup():
                run_setup(block, source, build)
            elif block.lang == "sh":
                state = run_sh(block, state, tmp)
            else:
                run_python(block, state, namespace)
        # The tutorial's exports put this build's mpm first on PATH and its package on sys.path.
        mpm = shutil.which("mpm", path=state["env"].get("PATH", ""))
        if mpm is None or os.path.realpath(mpm) != os.path.realpath(os.path.join(build, "bin", "mpm")):
            fail(f"after the tutorial, `mpm` on PATH is {mpm}, not the build's {build}/bin/mpm")
        mod = sys.modules.get("mpmplan")
        if mod is None or not os.path.realpath(mod.__file__).startswith(os.path.realpath(build) + os.sep):
            fail(f"the Python blocks imported mpmplan from {getattr(mod, '__file__', None)}, not from {build}")
    finally:
        os.chdir(source)
        if a.keep:
            print(f"scratch folder kept: {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"tutorial: all {len(blocks) - 1} runnable blocks passed in {time.monotonic() - t_start:.1f} s")


if __name__ == "__main__":
    main()
