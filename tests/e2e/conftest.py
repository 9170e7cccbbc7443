"""pytest fixtures for the end-to-end tests: every test gets its own real
tessera-server (own port, own --data), stopped after the test."""
import os
import pathlib
import shutil

import pytest

import tessera_e2e as t


def pytest_configure(config):
    missing = [p for p in (t.SERVER_BIN, t.WORKER_BIN) if not os.access(p, os.X_OK)]
    if not t.BIN_DIR or missing:
        raise pytest.UsageError("TESSERA_BIN_DIR must hold tessera-server and tessera-worker (missing: %s)" % missing)
    if not t.SCENES_DIR or not os.path.exists(t.scene_path("cornell.glb")):
        raise pytest.UsageError("TESSERA_SCENES_DIR must hold the generated scenes (build the 'scenes' target)")
    os.makedirs(t.TMP_ROOT, exist_ok=True)


@pytest.fixture
def start_server(request):
    """start_server(workers=1, data_dir=None, token=None, extra_args=()) -> started Server.
    Every server started through it is stopped (and its workers reaped) after the test;
    its log is printed when the test fails."""
    servers = []

    def start(**kw):
        kw.setdefault("name", request.node.name.replace("/", "_").replace("[", "-").replace("]", "")[:80])
        s = t.Server(**kw)
        servers.append(s)
        return s.start()

    yield start
    passed = getattr(request.node, "rep_call", None) is not None and request.node.rep_call.passed
    for s in servers:
        s.stop()
        if not passed:
            print("---- tessera-server log (%s) ----\n%s" % (s.data_dir, s.log()))
    if passed:  # keep the --data dirs and logs of failed tests only
        for s in servers:
            shutil.rmtree(os.path.dirname(s.data_dir), ignore_errors=True)


@pytest.fixture
def scratch():
    """A fresh folder under TESSERA_TEST_TMP, removed after the test."""
    d = t.new_tmp_dir("scratch")
    yield pathlib.Path(d)
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture
def server(start_server):
    """A server with one local worker."""
    return start_server(workers=1)


@pytest.fixture
def client(server):
    return server.client


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    setattr(item, "rep_" + rep.when, rep)
