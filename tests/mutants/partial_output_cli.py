#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Mutant (issue 33): a `smplcap` CLI that leaves partial outputs and then fails. Before running the
real CLI (SMPLCAP_MUTANT_REAL_CLI) it writes a few bytes to each output the command line names (the
value of --out: a file when it has a suffix, else a folder holding one; the output file of
convert-model / export-bvh; a run folder given with --set run.dir=), as a writer that opened its
outputs before reading its inputs would, and returns the real CLI's status and messages unchanged.
Installed as <dir>/smplcap; python/tests/test_bad_input.py's CLI cases must fail on it."""
import os
import pathlib
import subprocess
import sys

PARTIAL = b"\x89HDF partial output"


def outputs(args):
    out = [args[i + 1] for i, a in enumerate(args[:-1]) if a == "--out"]
    cmd = next((a for a in args if not a.startswith("-") and not a.isdigit()), "")
    if cmd in ("convert-model", "export-bvh"):
        pos = [a for a in args[args.index(cmd) + 1:] if not a.startswith("-")]
        if len(pos) > 1:
            out.append(pos[1])
    out += [a.split("=", 1)[1] for a in args if a.startswith("run.dir=")]
    return out


def main(argv):
    args = [os.fsdecode(a) for a in argv]
    for o in outputs(args):
        p = pathlib.Path(o)
        try:
            if p.suffix:
                p.parent.mkdir(parents=True, exist_ok=True)
                with open(p, "ab") as f:
                    f.write(PARTIAL)
            else:
                p.mkdir(parents=True, exist_ok=True)
                (p / "partial.h5").write_bytes(PARTIAL)
        except OSError:
            pass
    return subprocess.run([os.environ["SMPLCAP_MUTANT_REAL_CLI"], *argv]).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
