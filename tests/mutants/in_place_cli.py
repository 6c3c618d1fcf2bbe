#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Mutant (issue 33): a `smplcap` CLI that writes every output in place. It runs the real CLI
(SMPLCAP_MUTANT_REAL_CLI) with its outputs sent to a scratch folder, then copies each one onto its
final path by truncating and writing the existing file (the same inode, no temporary name, no
rename), in chunks. It honours SMPLCAP_TEST_STOP_AT where an in-place writer would: it stops itself
half-way through writing the named output and again when that output is complete. Installed as
<dir>/smplcap; python/tests/test_atomic_writes.py must fail on it (tests/mutants/run_mutants.py)."""
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile

POSITIONAL_OUT = {"make-synthetic-model": 0, "convert-model": 1, "init-checkpoint": 0, "export-bvh": 1}


def main(argv):
    real = os.environ["SMPLCAP_MUTANT_REAL_CLI"]
    stop_at = os.environ.pop("SMPLCAP_TEST_STOP_AT", "")
    args = list(argv)
    cmd = next(a for a in args if not a.startswith("-") and not a.isdigit())
    scratch = pathlib.Path(tempfile.mkdtemp(prefix="in_place_cli_"))
    moves = []  # (scratch path, final path)
    i = args.index(cmd)
    if "--out" in args:
        k = args.index("--out")
        final = pathlib.Path(args[k + 1])
        args[k + 1] = str(scratch / "out")
        moves.append((scratch / "out", final))
    if cmd in POSITIONAL_OUT:
        pos = [j for j in range(i + 1, len(args)) if not args[j].startswith("-") and not args[j - 1].startswith("--")]
        j = pos[POSITIONAL_OUT[cmd]]
        final = pathlib.Path(args[j])
        args[j] = str(scratch / final.name)
        moves.append((scratch / final.name, final))
    r = subprocess.run([real, *args], env=os.environ)
    if r.returncode != 0:
        return r.returncode
    for src, final in moves:
        files = [(p, final / p.relative_to(src)) for p in sorted(src.rglob("*")) if p.is_file()] if src.is_dir() \
            else [(src, final)]
        for s, f in files:
            f.parent.mkdir(parents=True, exist_ok=True)
            data = s.read_bytes()
            with open(f, "r+b" if f.exists() else "wb") as out:  # the same inode when it exists
                out.truncate(0)
                half = len(data) // 2
                out.write(data[:half])
                out.flush()
                if f.name == stop_at:
                    os.kill(os.getpid(), signal.SIGSTOP)  # "before rename": half written, in place
                out.write(data[half:])
            if f.name == stop_at:
                os.kill(os.getpid(), signal.SIGSTOP)  # "after rename": complete
    shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
