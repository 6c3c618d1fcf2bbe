# SPDX-License-Identifier: BSD-3-Clause
import os
import pathlib

import pytest


@pytest.fixture(scope="session")
def synthetic_model_path(tmp_path_factory):
    """The synthetic SMPL-format model written once per test session (.h5)."""
    import smplcap
    d = tmp_path_factory.mktemp("model")
    return smplcap.make_synthetic_model(str(d / "synthetic.h5"))


_REPO = pathlib.Path(__file__).resolve().parents[2]
# Shipped sample files (tests/samples/SOURCES.md gives origin, commit and licence of each).
SAMPLES = pathlib.Path(os.environ.get("SMPLCAP_SAMPLES", str(_REPO / "tests" / "samples")))
# Files whose licence keeps them out of the project: looked for here (default ../shared/data beside
# the checkout).
EXTERNAL_DATA = pathlib.Path(os.environ.get("SMPLCAP_EXTERNAL_DATA", str(_REPO.parent / "shared" / "data")))
_NOT_SHIPPED = {
    "lsp_ext": "LSP-extended is research-only and its source repository has no licence",
    "openpose_body25_seq": "its source repository has no licence",
}
# The exact paths that may be missing (tests/samples/SOURCES.md, "Not shipped").
_NOT_SHIPPED_FILES = ("lsp_ext/joints.mat", "openpose_body25_seq")


def _not_shipped_reason(rel):
    return (f"sample file {rel} not found: {_NOT_SHIPPED[rel.split('/')[0]]}, so it is not shipped in "
            f"tests/samples; set SMPLCAP_EXTERNAL_DATA to a folder holding it")


def sample_file(rel):
    """Path of sample file `rel` (tests/samples, else SMPLCAP_EXTERNAL_DATA); skips the test with a
    message naming the file and why it is missing."""
    for base in (SAMPLES, EXTERNAL_DATA):
        p = base / rel
        if p.exists():
            return str(p)
    if rel in _NOT_SHIPPED_FILES:
        pytest.skip(_not_shipped_reason(rel))
    pytest.skip(f"sample file {rel} missing from {SAMPLES}")


@pytest.fixture(scope="session")
def shared_data():
    """sample_file as a fixture: shared_data("coco/test_coco.json") → path (or the test skips)."""
    return sample_file


# Under SMPLCAP_NO_SKIP=1 (.ci/run sets it) a skip is a failure, so a test CI is expected to run
# cannot vanish: a missing package, a CLI that was not built, a fixture that did not install. The
# skips that stay allowed are exactly these reasons (the whole text, not a part of it): a sample
# file whose licence keeps it out of the project. No test of the suite uses them now (the tests of
# those formats write their own files in the real format); they stay for a test that needs the
# real file itself.
_ALLOWED_SKIPS = frozenset(_not_shipped_reason(rel) for rel in _NOT_SHIPPED_FILES)


def _skip_reason(rep):
    lr = rep.longrepr
    reason = str(lr[2]) if isinstance(lr, tuple) and len(lr) == 3 else str(lr)
    return reason[len("Skipped: "):] if reason.startswith("Skipped: ") else reason


def _fail_forbidden_skip(rep):
    if rep.skipped and os.environ.get("SMPLCAP_NO_SKIP") == "1" and not hasattr(rep, "wasxfail"):
        reason = _skip_reason(rep)
        if reason not in _ALLOWED_SKIPS:
            rep.outcome = "failed"
            rep.longrepr = f"skipped under SMPLCAP_NO_SKIP=1 (CI expects this test to run): {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    _fail_forbidden_skip(outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    _fail_forbidden_skip(outcome.get_result())
