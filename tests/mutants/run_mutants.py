#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The suite tests itself (issue 33): each deliberately broken program here runs against the test
it exists for, which must FAIL on it. A mutant "survives" when its test passes; this script (the
ctest entry `mutants`, run by ./dev.sh test) then fails. It also fails when a mutant did not take
effect (its "active" marker missing) or when the test broke for another reason (not a test
failure: a collection error, a crash), since neither shows that the test catches the bug.

| mutant | what it breaks | the test that must fail |
|---|---|---|
| in_place_cli.py | a CLI writing every output in place (truncate + write, same inode, no temporary name, no rename) | python/tests/test_atomic_writes.py |
| partial_output_cli.py | a CLI leaving partial outputs, then failing with the right message | python/tests/test_bad_input.py (CLI cases) |
| smoothing_refiner.py | a refiner that only smooths its start (5-frame moving average) | python/tests/test_learning.py (refinement) |
| drop_optimiser_state.cpp | an optimiser round trip that drops the optimisers' state | tests/nets Checkpoint.RoundTripWithOptimisers |
| in_place_write_atomically.cpp | write_atomically writing the final path in place | tests/core AtomicWrite.KilledMidWriteLeavesTheOldFile |

Usage: run_mutants.py --cli BIN/smplcap --pythonpath BUILD/python --test-nets T --test-core T
       --drop-optimiser-state LIB.so --in-place-write-atomically LIB.so"""
import argparse
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
TESTS = HERE.parents[1] / "python" / "tests"


def _env(**extra):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("SMPLCAP_NO_SKIP", None)  # a mutant run only needs the named test to fail
    env.update(extra)
    return env


def pytest_mutant(name, a, test_file, select, *, bin_dir=None, plugin=None, min_failed=1):
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-s", str(TESTS / test_file), "-k", select]
    if min_failed == 1:
        cmd.append("-x")
    env = _env(PYTHONPATH=os.pathsep.join(filter(None, [a.pythonpath, str(HERE), str(TESTS)])))
    if plugin:
        cmd[3:3] = ["-p", plugin]
    if bin_dir:
        env["SMPLCAP_BIN"] = str(bin_dir)
        env["SMPLCAP_MUTANT_REAL_CLI"] = a.cli
    return _judge(name, f"{test_file} -k '{select}'", subprocess.run(cmd, capture_output=True, text=True, env=env,
                                                                     timeout=600), min_failed)


def _judge(name, test, r, min_failed=1):
    out = r.stdout + r.stderr
    active = f"mutant {name}: active" in out or name.endswith("_cli")
    m = re.search(r"(\d+) failed", out)
    failed = max(int(m.group(1)) if m else 0, len(re.findall(r"^FAILED ", out, re.M)))
    broken = re.search(r"\d+ errors?\b|INTERNALERROR|Segmentation fault", out)
    if not active:
        verdict = f"NOT ACTIVE (the mutant did not load)"
    elif broken:
        verdict = f"BROKE THE TEST another way ({broken.group(0)})"
    elif r.returncode != 0 and failed >= min_failed:
        verdict = "killed"
    else:
        verdict = f"SURVIVED (exit {r.returncode}, {failed} failed)"
    first = next((line for line in out.splitlines() if re.match(r"(E  |.*Failure|.*AssertionError)", line)), "")
    return name, test, verdict, failed, first.strip()[:160]


def gtest_mutant(name, exe, test, preload):
    r = subprocess.run([exe, f"--gtest_filter={test}"], capture_output=True, text=True, timeout=300,
                       env=_env(LD_PRELOAD=preload))
    out = r.stdout + r.stderr
    failed = len(re.findall(r"^\[  FAILED  \] " + re.escape(test), out, re.M))
    r2 = type("R", (), dict(returncode=r.returncode, stdout=out + f"\n{failed} failed\n", stderr=""))
    if f"mutant {name}: active" not in out:
        return name, test, "NOT ACTIVE (LD_PRELOAD did not interpose)", 0, ""
    return _judge(name, test, r2)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--cli", required=True)
    p.add_argument("--pythonpath", required=True)
    p.add_argument("--test-nets", required=True)
    p.add_argument("--test-core", required=True)
    p.add_argument("--drop-optimiser-state", required=True)
    p.add_argument("--in-place-write-atomically", required=True)
    a = p.parse_args()
    for k in ("cli", "pythonpath", "test_nets", "test_core", "drop_optimiser_state", "in_place_write_atomically"):
        setattr(a, k, os.path.abspath(getattr(a, k)))
    work = pathlib.Path(tempfile.mkdtemp(prefix="smplcap_mutants_"))
    bins = {}
    for cli in ("in_place_cli", "partial_output_cli"):
        d = work / cli
        d.mkdir()
        shutil.copy(HERE / f"{cli}.py", d / "smplcap")
        os.chmod(d / "smplcap", 0o755)
        bins[cli] = d
    runs = [
        lambda: pytest_mutant("in_place_cli", a, "test_atomic_writes.py", "export-bvh or init-checkpoint",
                              bin_dir=bins["in_place_cli"], min_failed=2),
        lambda: pytest_mutant("partial_output_cli", a, "test_bad_input.py",
                              "test_cli_errors and (model.pkl or result.h5 or checkpoint.pt or config.yaml-NaN)",
                              bin_dir=bins["partial_output_cli"], min_failed=9),
        lambda: pytest_mutant("smoothing_refiner", a, "test_learning.py", "refinement", plugin="smoothing_refiner"),
        lambda: gtest_mutant("drop_optimiser_state", a.test_nets, "Checkpoint.RoundTripWithOptimisers",
                             a.drop_optimiser_state),
        lambda: gtest_mutant("in_place_write_atomically", a.test_core, "AtomicWrite.KilledMidWriteLeavesTheOldFile",
                             a.in_place_write_atomically),
    ]
    results = []
    for run in runs:
        t0 = time.monotonic()
        results.append((*run(), time.monotonic() - t0))
    shutil.rmtree(work, ignore_errors=True)
    print("mutant | test | verdict | failed cases | seconds | first failure")
    for name, test, verdict, failed, first, s in results:
        print(f"{name} | {test} | {verdict} | {failed} | {s:.1f} | {first}")
    survivors = [r for r in results if r[2] != "killed"]
    if survivors:
        print(f"{len(survivors)} mutant(s) not killed: {', '.join(r[0] for r in survivors)}")
        return 1
    print(f"all {len(results)} mutants killed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
