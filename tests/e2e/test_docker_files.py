"""docker/compose.yaml and docker/Dockerfile, checked without Docker:
the services are wired as a farm should be, every command line they run is
accepted by the real binaries (each is started here, with the hosts, ports
and paths swapped for local ones), and the Dockerfile's package lists come
from docker/debian-packages.txt, the one list."""
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time

import pytest
import yaml

import tessera_e2e as t
import tessera_farm as f

SOURCE_DIR = os.environ.get("TESSERA_SOURCE_DIR") or os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DOCKER_DIR = os.path.join(SOURCE_DIR, "docker")
# Which image carries each binary (docker/debian-packages.txt's third column).
BINARIES = {"tessera-server": (t.SERVER_BIN, "server"),
            "tessera-validate": (os.path.join(t.BIN_DIR, "tessera-validate"), "server"),
            "tessera-worker": (t.WORKER_BIN, "worker"),
            # the worker's image reader, loaded on the first image it reads
            "libtessera_image_io.so": (os.path.join(t.BIN_DIR, "..", "lib", "libtessera_image_io.so"), "worker")}
# Libraries that debian:12-slim already has.
BASE_PACKAGES = {"libc6", "libstdc++6", "libgcc-s1", "zlib1g"}


def compose():
    with open(os.path.join(DOCKER_DIR, "compose.yaml")) as fh:
        return yaml.safe_load(fh)


def package_columns():
    """The first column, and the second by the image (third column) that installs it."""
    first, second = [], {"server": [], "worker": []}
    with open(os.path.join(DOCKER_DIR, "debian-packages.txt")) as fh:
        for line in fh:
            words = line.split()
            if not words or words[0].startswith("#"):
                continue
            first.append(words[0])
            if len(words) > 1:
                assert len(words) == 3, "a runtime package without its images: %s" % line
                images = words[2].split(",")
                assert images and set(images) <= set(second), line
                for image in images:
                    second[image].append(words[1])
    return first, second


def dockerfile_stages():
    """[(stage name, base, [(INSTRUCTION, argument text)])] with continuations
    joined; a base named by a global ARG (FROM ${BINARIES}) is that ARG's default."""
    with open(os.path.join(DOCKER_DIR, "Dockerfile")) as fh:
        text = fh.read()
    logical, cur = [], ""
    for raw in text.splitlines():
        if not cur and (not raw.strip() or raw.lstrip().startswith("#")):
            continue
        if raw.rstrip().endswith("\\"):
            cur += raw.rstrip()[:-1] + " "
            continue
        logical.append(cur + raw)
        cur = ""
    stages, global_args = [], {}
    for line in logical:
        word, _, rest = line.strip().partition(" ")
        word = word.upper()
        if word == "ARG" and not stages:
            name, _, default = rest.strip().partition("=")
            global_args[name] = default
        elif word == "FROM":
            m = re.match(r"(\S+)(?:\s+AS\s+(\S+))?", rest.strip(), re.I)
            base = re.sub(r"\$\{(\w+)\}", lambda a: global_args[a.group(1)], m.group(1))
            stages.append((m.group(2) or base, base, []))
        else:
            assert stages, "instruction before FROM: %s" % line
            stages[-1][2].append((word, rest.strip()))
    return stages


def stage_chain_instructions(stages, name):
    """A stage's instructions after those of the stages it is built FROM, in build order."""
    by_name = {s[0]: s for s in stages}
    chain = []
    while name in by_name:
        chain.append(by_name[name])
        name = by_name[name][1]
    return [ins for _, _, instrs in reversed(chain) for ins in instrs]


def stage_settings(stages, name):
    """ENTRYPOINT, CMD and HEALTHCHECK of a stage, inherited from its bases."""
    return {word: arg for word, arg in stage_chain_instructions(stages, name)
            if word in ("ENTRYPOINT", "CMD", "HEALTHCHECK")}


def exec_form(arg):
    assert arg.startswith("["), "not the exec (JSON) form: %s" % arg
    return json.loads(arg)


def localize(argv, env):
    """A container's command line with its hosts, ports and paths made local."""
    out = list(argv)
    for i, a in enumerate(out[:-1]):
        v = out[i + 1]
        if a == "--listen":
            out[i + 1] = "127.0.0.1:%d" % env["port"]
        elif a == "--server":
            assert re.match(r"^http://server:%d/?$" % env["container_port"], v), "worker --server %s" % v
            out[i + 1] = "http://127.0.0.1:%d" % env["port"]
        elif a == "--queue":
            assert v == "redis://redis:6379", "--queue %s (the redis service)" % v
            out[i + 1] = env["redis"]
        elif a == "--token-file":
            assert v.startswith("/run/secrets/"), "--token-file %s is not a secret" % v
            out[i + 1] = env["token_file"]
        elif a in ("--data", "--cache"):
            out[i + 1] = os.path.join(env["dir"], a.strip("-"))
    return out


@pytest.fixture
def local_env():
    d = t.new_tmp_dir("docker-files")
    redis = f.Redis(os.path.join(d, "redis")).start()
    token = "docker-files-test-token-0123456789"
    token_file = os.path.join(d, "tessera_token")
    with open(token_file, "w") as fh:
        fh.write(token + "\n")
    env = {"dir": d, "redis": redis.url, "token": token, "token_file": token_file, "container_port": 8080}
    procs = []
    env["procs"] = procs
    yield env
    for p in procs:
        if p.poll() is None:
            p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
    redis.stop()
    shutil.rmtree(d, ignore_errors=True)


def run_farm(env, server_argv, worker_argv, healthcheck):
    """Starts the server and a worker from these command lines (binary first),
    checks the server gets healthy, its healthcheck (argv, from a function of
    the local port) passes and the worker joins the farm."""
    env["port"] = t.free_port()
    server = localize(server_argv, env)
    server[0] = BINARIES[server[0]][0]
    log = open(os.path.join(env["dir"], "server.log"), "ab")
    sp = subprocess.Popen(server, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    env["procs"].append(sp)
    client = t.Client("http://127.0.0.1:%d" % env["port"], token=env["token"])

    def server_log():
        with open(os.path.join(env["dir"], "server.log"), "rb") as fh:
            return fh.read().decode(errors="replace")

    deadline = time.time() + 20
    while not client.healthy():
        assert sp.poll() is None, "the server of %s exited %s:\n%s" % (server_argv, sp.returncode, server_log())
        assert time.time() < deadline, "the server of %s is not healthy:\n%s" % (server_argv, server_log())
        time.sleep(0.05)
    check = healthcheck(env["port"])
    p = subprocess.run(check, capture_output=True, timeout=20)
    assert p.returncode == 0, "healthcheck %s failed: %r" % (check, p)

    worker = localize(worker_argv, env)
    worker[0] = BINARIES[worker[0]][0]
    wlog = os.path.join(env["dir"], "worker.log")
    with open(wlog, "ab") as fh:
        wp = subprocess.Popen(worker, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    env["procs"].append(wp)
    deadline = time.time() + 15
    while not [w for w in client.workers() if w["pid"] == wp.pid and w["alive"]]:
        assert wp.poll() is None, "the worker of %s exited %s:\n%s" % (worker_argv, wp.returncode,
                                                                      t.read_bytes(wlog).decode(errors="replace"))
        assert time.time() < deadline, "the worker of %s did not join" % worker_argv
        time.sleep(0.05)
    assert client.get_json("/api/v1/workers")["queue"] == "redis"
    for p in (wp, sp):
        p.terminate()
        p.wait(timeout=15)
        assert p.returncode == 0, "%s exited %d on SIGTERM" % (p.args, p.returncode)


def test_bad_flags_are_refused():
    """The check below is meaningful: an unknown flag makes each binary exit 2."""
    for argv in ([t.SERVER_BIN, "--no-such-flag", "1"],
                 [t.WORKER_BIN, "--server", "http://127.0.0.1:9", "--queue", "redis://127.0.0.1:9", "--no-such-flag"]):
        p = subprocess.run(argv, capture_output=True, timeout=20)
        assert p.returncode == 2 and b"unknown option --no-such-flag" in p.stderr, p
    p = subprocess.run([t.SERVER_BIN, "--help"], capture_output=True, timeout=20)
    assert p.returncode == 0 and b"--queue" in p.stderr, p


def test_compose_services():
    doc = compose()
    services = doc["services"]
    assert set(services) >= {"redis", "server", "worker"}, services
    volumes = doc.get("volumes") or {}
    secrets = doc.get("secrets") or {}

    def mounts(service):
        out = {}
        for v in service.get("volumes", []):
            if isinstance(v, str):
                src, _, target = v.partition(":")
                out[target.split(":")[0]] = src
            else:
                out[v["target"]] = v.get("source")
        return out

    # Redis: Debian's, built from the Dockerfile (no image from a registry);
    # AOF on, its /data on a named volume, its port on the farm's network only.
    redis = services["redis"]
    assert redis["build"]["target"] == "redis" and redis["build"]["dockerfile"] == "docker/Dockerfile", redis
    cmd = redis_command()
    assert cmd[0] == "redis-server", cmd
    assert cmd[cmd.index("--appendonly") + 1] == "yes", cmd
    assert "/data" in mounts(redis) and mounts(redis)["/data"] in volumes, (mounts(redis), volumes)
    assert "ports" not in redis, "Redis has no password: its port must not be published"

    # Server: --data on a named volume, token from a secret, /healthz healthcheck.
    server = services["server"]
    scmd = server["command"]
    data = scmd[scmd.index("--data") + 1]
    assert data in mounts(server) and mounts(server)[data] in volumes, (data, mounts(server))
    assert scmd[scmd.index("--workers") + 1] == "0", scmd
    assert scmd[scmd.index("--queue") + 1] == "redis://redis:6379", scmd
    token_file = scmd[scmd.index("--token-file") + 1]
    secret = os.path.basename(token_file)
    assert token_file == "/run/secrets/" + secret and secret in server.get("secrets", []) and secret in secrets, (
        token_file, server.get("secrets"), secrets)
    test = server["healthcheck"]["test"]
    assert test[0] in ("CMD", "CMD-SHELL") and any("/healthz" in w for w in test), test
    listen_port = int(scmd[scmd.index("--listen") + 1].rsplit(":", 1)[1])
    assert any(":%d/healthz" % listen_port in w for w in test), test
    assert server["build"]["target"] == "server" and server["build"]["dockerfile"] == "docker/Dockerfile"

    # Workers: scalable (no fixed name, host port or worker id), same secret, the server's port.
    worker = services["worker"]
    for key in ("container_name", "ports", "hostname"):
        assert key not in worker, "worker has %s: it cannot be scaled" % key
    wcmd = worker["command"]
    assert "--worker-id" not in wcmd, wcmd
    assert wcmd[wcmd.index("--server") + 1] == "http://server:%d" % listen_port, wcmd
    # The name the workers reach the server by passes its Host check (DNS-rebinding defence).
    assert "--public-host" in scmd and "server" in scmd[scmd.index("--public-host") + 1].split(","), scmd
    assert wcmd[wcmd.index("--queue") + 1] == "redis://redis:6379", wcmd
    assert wcmd[wcmd.index("--token-file") + 1] == token_file and secret in worker.get("secrets", []), wcmd
    assert worker["build"]["target"] == "worker"
    # One lease for the farm: the server's and the workers' agree (30 s when neither sets it).
    lease = [c[c.index("--lease-seconds") + 1] if "--lease-seconds" in c else "30" for c in (scmd, wcmd)]
    assert float(lease[0]) == float(lease[1]), (scmd, wcmd)
    # The secret is a file next to compose.yaml that people create (not committed).
    assert "file" in secrets[secret], secrets


def redis_command():
    """The redis service's command line: compose's, else its image's ENTRYPOINT + CMD."""
    cmd = compose()["services"]["redis"].get("command")
    if cmd is not None:
        return shlex.split(cmd) if isinstance(cmd, str) else list(cmd)
    settings = stage_settings(dockerfile_stages(), "redis")
    return exec_form(settings["ENTRYPOINT"]) + exec_form(settings["CMD"])


def test_compose_redis_command_runs():
    """The redis service's flags are real redis-server 7.0 flags (Debian's),
    protected mode set explicitly (off: no password, a private network)."""
    cmd = redis_command()
    assert cmd[cmd.index("--protected-mode") + 1] == "no", cmd
    d = t.new_tmp_dir("docker-redis")
    port = t.free_port()
    # Its address and folder are the container's: replaced here (redis-server
    # applies each flag in turn, and a missing --dir stops it at once).
    pairs = [(a, b) for a, b in zip(cmd[1::2], cmd[2::2]) if a not in ("--bind", "--dir")]
    argv = [f.REDIS_SERVER] + [w for pair in pairs for w in pair] + ["--port", str(port), "--bind", "127.0.0.1", "--dir", d,
                                         "--daemonize", "no", "--logfile", ""]
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    try:
        deadline = time.time() + 10
        while True:
            assert p.poll() is None, "redis-server %s exited: %s" % (cmd, p.stdout.read().decode(errors="replace"))
            try:
                c = f.Resp("127.0.0.1", port, timeout=1)
                break
            except OSError:
                assert time.time() < deadline, "redis-server %s does not answer" % cmd
                time.sleep(0.05)
        try:
            for flag, value in pairs:
                if flag.startswith("--"):
                    assert c.command("CONFIG", "GET", flag[2:]) == [flag[2:].encode(), value.encode()], flag
        finally:
            c.close()
    finally:
        p.terminate()
        p.wait(timeout=10)
        shutil.rmtree(d, ignore_errors=True)


def test_compose_command_lines_run(local_env):
    """compose.yaml's server and worker commands, started for real (entrypoints from the Dockerfile)."""
    doc = compose()
    stages = dockerfile_stages()
    entry = {name: exec_form(stage_settings(stages, name)["ENTRYPOINT"]) for name in ("server", "worker")}
    assert entry == {"server": ["tessera-server"], "worker": ["tessera-worker"]}, entry
    server = doc["services"]["server"]
    worker = doc["services"]["worker"]
    local_env["container_port"] = int(server["command"][server["command"].index("--listen") + 1].rsplit(":", 1)[1])
    # The host port may be moved with TESSERA_PORT; 8080 by default.
    ports = [re.sub(r"^\$\{TESSERA_PORT:-(\d+)\}", r"\1", str(p)) for p in server["ports"]]
    assert "%d:%d" % (local_env["container_port"], local_env["container_port"]) in ports, server["ports"]
    test = server["healthcheck"]["test"]

    def healthcheck(port):
        words = test[1:] if test[0] == "CMD" else ["sh", "-c", test[1]]
        return [w.replace(":%d/" % local_env["container_port"], ":%d/" % port) for w in words]

    run_farm(local_env, entry["server"] + server["command"], entry["worker"] + worker["command"], healthcheck)


def test_dockerfile_command_lines_run(local_env):
    """The Dockerfile's own ENTRYPOINT + CMD (docker run without compose) and its HEALTHCHECK."""
    stages = dockerfile_stages()
    server = stage_settings(stages, "server")
    worker = stage_settings(stages, "worker")
    server_argv = exec_form(server["ENTRYPOINT"]) + exec_form(server["CMD"])
    worker_argv = exec_form(worker["ENTRYPOINT"]) + exec_form(worker["CMD"])
    local_env["container_port"] = int(server_argv[server_argv.index("--listen") + 1].rsplit(":", 1)[1])
    exposed = [arg for word, arg in next(s for s in stages if s[0] == "server")[2] if word == "EXPOSE"]
    assert str(local_env["container_port"]) in " ".join(exposed).split(), exposed
    hc = server["HEALTHCHECK"]
    m = re.search(r"\bCMD\s+(.*)$", hc)
    assert m and "/healthz" in m.group(1), hc

    def healthcheck(port):
        return ["sh", "-c", m.group(1).replace(":%d/" % local_env["container_port"], ":%d/" % port)]

    run_farm(local_env, server_argv, worker_argv, healthcheck)


def shell_commands(text):
    """A RUN's shell text -> its commands between && / ; as token lists (quotes respected)."""
    lex = shlex.shlex(text, posix=True, punctuation_chars=True)
    lex.whitespace_split = True
    commands, cur = [], []
    for tok in lex:
        if tok in ("&&", ";", "||"):
            commands.append(cur)
            cur = []
        else:
            cur.append(tok)
    commands.append(cur)
    return [c for c in commands if c]


def pipeline_output(run_text, packages_file):
    """Runs what feeds a RUN's `... | xargs apt-get install` on the real list file -> the package names."""
    for cmd in shell_commands(run_text):
        if "apt-get" not in cmd or "install" not in cmd:
            continue
        assert "xargs" in cmd and cmd.index("xargs") < cmd.index("apt-get"), "apt-get install not fed by xargs: %s" % cmd
        at = cmd.index("xargs")
        assert at > 0 and cmd[at - 1] == "|", cmd
        args = cmd[cmd.index("install") + 1:]
        assert all(w.startswith("-") for w in args), "packages named in the Dockerfile: %s" % cmd
        feed = cmd[:at - 1]
        shell = " ".join(w if w == "|" else shlex.quote(packages_file if w == "/tmp/debian-packages.txt" else w)
                         for w in feed)
        p = subprocess.run(["sh", "-c", shell], capture_output=True, timeout=20)
        assert p.returncode == 0, p
        return p.stdout.decode().split()
    return None


def test_dockerfile_packages_come_from_the_one_list():
    first, second = package_columns()
    packages_file = os.path.join(DOCKER_DIR, "debian-packages.txt")
    stages = dockerfile_stages()
    installs = {}
    for name, base, instrs in stages:
        for word, arg in instrs:
            if word == "RUN" and re.search(r"apt-get\s+install", arg):
                assert "/tmp/debian-packages.txt" in arg, "stage %s installs from another list: %s" % (name, arg)
                assert [a for w, a in instrs if w == "COPY" and "docker/debian-packages.txt" in a], name
                installs[name] = pipeline_output(arg, packages_file)
            if word == "RUN":
                for cmd in shell_commands(arg):  # no apt-get install of packages named here
                    if "install" in cmd and ("apt-get" in cmd or "apt" in cmd) and "xargs" not in cmd:
                        raise AssertionError("stage %s installs packages it names itself: %s" % (name, cmd))
    assert set(installs) == {"build", "server", "worker", "redis"}, installs
    assert installs["redis"] == ["redis-server"], installs["redis"]
    # Build stage: the first column, less what only tests and the browser need.
    build = installs["build"]
    assert set(build) <= set(first) and len(build) == len(set(build)), build
    left_out = set(first) - set(build)
    for p in left_out:
        assert not p.endswith("-dev") and p not in ("cmake", "ninja-build", "protobuf-compiler", "pkg-config",
                                                   "build-essential"), "the build stage lacks %s" % p
    assert {"libhiredis-dev", "libembree-dev", "protobuf-compiler", "cmake", "ninja-build"} <= set(build)
    # What the build's own Python scripts import (found: the image build
    # stopped at docs/openapi.yaml, with no python3-yaml in the build stage).
    for script in ("server/openapi/embed_openapi.py",):
        with open(os.path.join(SOURCE_DIR, script)) as fh:
            imported = re.findall(r"^(?:import|from)\s+(\w+)", fh.read(), re.M)
        for module in set(imported) - set(sys.stdlib_module_names):
            assert "python3-" + module in build, "%s imports %s: the build stage lacks python3-%s" % (script, module, module)
    # Each image: exactly the runtime packages the third column gives it.
    for image in ("server", "worker"):
        assert installs[image] == second[image], (image, installs[image], second[image])
    # The point of two lists: the server image renders nothing.
    assert not {"libembree3-3", "libopenimageio2.4"} & set(second["server"]), second["server"]
    # The Makefile installs from the same file.
    with open(os.path.join(SOURCE_DIR, "Makefile")) as fh:
        assert "docker/debian-packages.txt" in fh.read()


def _package_of(path):
    candidates = [path, os.path.realpath(path)]
    for c in list(candidates):
        if c.startswith("/lib"):
            candidates.append("/usr" + c)
        candidates.append(os.path.realpath(c))
    for c in candidates:
        p = subprocess.run(["dpkg", "-S", c], capture_output=True, timeout=20)
        if p.returncode == 0:
            return p.stdout.decode().split(":")[0].strip()
    return None


@pytest.mark.skipif(not shutil.which("dpkg") or not shutil.which("readelf"), reason="needs dpkg and readelf")
def test_runtime_packages_cover_the_binaries_libraries():
    """Every shared library each binary links directly comes from a runtime
    package (column 2) of the image that carries it (column 3)."""
    _, second = package_columns()
    missing = {}
    for name, (binary, image) in BINARIES.items():
        needed = re.findall(r"\(NEEDED\).*\[(.+?)\]", subprocess.run(["readelf", "-d", binary], capture_output=True,
                                                                    timeout=20).stdout.decode())
        ldd = subprocess.run(["ldd", binary], capture_output=True, timeout=20).stdout.decode()
        paths = dict(re.findall(r"^\s*(\S+) => (\S+)", ldd, re.M))
        for lib in needed:
            pkg = _package_of(paths.get(lib, lib))
            assert pkg, "%s: no Debian package has %s" % (name, lib)
            if pkg not in second[image] and pkg not in BASE_PACKAGES:
                missing.setdefault(pkg, []).append("%s (%s, %s image)" % (lib, name, image))
    assert not missing, "runtime images would lack: %s" % missing
    stages = dockerfile_stages()
    hc = stage_settings(stages, "server")["HEALTHCHECK"]
    assert "curl" not in hc or "curl" in second["server"], "the healthcheck needs curl in the server image"


def test_build_stage_install_reads_images(tmp_path):
    """The build stage's mkdir/cp commands, replayed with /build -> this build and
    /opt/tessera -> a temporary folder: the installed worker finds its image
    module (lib/ beside bin/) and renders a scene with a probe."""
    build_stage = next(s for s in dockerfile_stages() if s[0] == "build")
    install = [cmd for word, arg in build_stage[2] if word == "RUN"
               for cmd in shell_commands(arg) if cmd[0] in ("mkdir", "cp")]
    assert any("libtessera_image_io.so" in " ".join(c) for c in install), "the build stage does not install the image module"
    build = os.path.abspath(os.path.join(t.BIN_DIR, ".."))
    opt = str(tmp_path / "opt")
    for cmd in install:
        argv = [a.replace("/opt/tessera", opt) if a.startswith("/opt/tessera") else
                a.replace("/build", build, 1) if a.startswith("/build") else a for a in cmd]
        subprocess.run(argv, check=True, timeout=60)
    env = {k: v for k, v in os.environ.items() if k != "TESSERA_IMAGE_IO_MODULE"}
    out = str(tmp_path / "probe.exr")
    p = subprocess.run([os.path.join(opt, "bin", "tessera-worker"), "render", os.path.join(t.SCENES_DIR, "probe_scene.glb"),
                        "--probe", os.path.join(t.SCENES_DIR, "sky.hdr"), "--width", "8", "--height", "8", "--spp", "1",
                        "--quiet", "-o", out], capture_output=True, timeout=60, env=env)
    assert p.returncode == 0, p.stderr.decode()
    assert os.path.getsize(out) > 0
    # Moved elsewhere and named in TESSERA_IMAGE_IO_MODULE, it is found there.
    moved = str(tmp_path / "elsewhere.so")
    shutil.move(os.path.join(opt, "lib", "libtessera_image_io.so"), moved)
    render = [os.path.join(opt, "bin", "tessera-worker"), "render", os.path.join(t.SCENES_DIR, "probe_scene.glb"),
              "--probe", os.path.join(t.SCENES_DIR, "sky.hdr"), "--width", "8", "--height", "8", "--spp", "1",
              "--quiet", "-o", out]
    p = subprocess.run(render, capture_output=True, timeout=60, env=dict(env, TESSERA_IMAGE_IO_MODULE=moved))
    assert p.returncode == 0, p.stderr.decode()
    # Without it, reading the probe fails with one clear line and exit 3
    # (a broken installation, not bad input: that is exit 2).
    p = subprocess.run(render, capture_output=True, timeout=60, env=env)
    err = p.stderr.decode()
    assert p.returncode == 3, (p.returncode, err)
    assert err.count("\n") == 1 and "broken installation: cannot load libtessera_image_io.so" in err, err
    # A farm worker checks at start, before it takes any work.
    p = subprocess.run([os.path.join(opt, "bin", "tessera-worker"), "--server", "http://127.0.0.1:9",
                        "--queue", "redis://127.0.0.1:9"], capture_output=True, timeout=60, env=env)
    assert p.returncode == 3 and "broken installation" in p.stderr.decode(), (p.returncode, p.stderr.decode())


def stage_volumes(instrs):
    return [v for word, arg in instrs if word == "VOLUME"
            for v in (json.loads(arg) if arg.startswith("[") else arg.split())]


def test_volumes_belong_to_the_user_the_images_run_as():
    """A new volume copies its folder from the image, owner included; a VOLUME
    folder the image lacks comes out root's. The images run as a non-root user,
    so each VOLUME folder, and the worker's cache in its container layer, must
    be made and given to that user before USER (found: the server exited on
    'Permission denied [/data/scenes]' and restart-looped, and a worker failed
    every job on its /cache)."""
    stages = dockerfile_stages()
    worker_cmd = exec_form(stage_settings(stages, "worker")["CMD"])
    folders = {"server": [], "worker": [worker_cmd[worker_cmd.index("--cache") + 1]], "redis": []}
    for name, extra in folders.items():
        instrs = stage_chain_instructions(stages, name)
        users = [(i, arg) for i, (word, arg) in enumerate(instrs) if word == "USER"]
        assert users and users[-1][1] not in ("root", "0"), "stage %s runs as root" % name
        at, user = users[-1]
        wanted = stage_volumes(instrs) + extra
        assert wanted, "stage %s has no folder of its own" % name
        runs_before_user = " ".join(arg for word, arg in instrs[:at] if word == "RUN")
        for v in wanted:
            assert re.search(r"mkdir -p [^&]*%s\b" % re.escape(v), runs_before_user), "%s: %s is never made" % (name, v)
            assert re.search(r"chown %s(:%s)? [^&]*%s\b" % (re.escape(user), re.escape(user), re.escape(v)),
                             runs_before_user), "%s: %s is not given to %s" % (name, v, user)


def test_no_service_leaves_an_anonymous_volume():
    """Every VOLUME of a service's image has a named volume of compose.yaml
    mounted on it: a VOLUME left bare becomes an anonymous volume per
    container, which `down` leaves behind (found: one per worker ever run)."""
    stages = dockerfile_stages()
    doc = compose()
    for name, service in doc["services"].items():
        mounted = {}
        for v in service.get("volumes", []):
            src, _, target = v.partition(":") if isinstance(v, str) else (v.get("source"), None, v["target"])
            mounted[target.split(":")[0]] = src
        for v in stage_volumes(stage_chain_instructions(stages, service["build"]["target"])):
            assert mounted.get(v) in (doc.get("volumes") or {}), "%s: VOLUME %s has no named volume" % (name, v)


def test_the_build_context_leaves_out_the_secret_and_the_build_trees():
    """compose builds from the repository root; COPY . /src would otherwise put
    the token into an image layer and send hundreds of MB of build trees."""
    assert compose()["services"]["server"]["build"]["context"] == ".."
    with open(os.path.join(SOURCE_DIR, ".dockerignore")) as fh:
        patterns = {line.strip() for line in fh if line.strip() and not line.startswith("#")}
    for needed in ("docker/tessera-token.txt", "build/", "bench/.venv/", "tests/browser/node_modules/", "tests/contract/.venv/", ".git"):
        assert needed in patterns, ".dockerignore lacks %s: %s" % (needed, sorted(patterns))


def test_a_worker_whose_cache_it_cannot_write_stops_at_once(tmp_path):
    """A worker that cannot write its cache says so and exits 3 before it takes
    a task (it failed every job it touched instead)."""
    in_the_way = tmp_path / "a-file"
    in_the_way.write_text("not a folder")
    r = subprocess.run([t.WORKER_BIN, "--server", "http://127.0.0.1:9", "--queue", "redis://127.0.0.1:9",
                        "--cache", str(in_the_way / "cache")], capture_output=True, timeout=60)
    err = r.stderr.decode()
    assert r.returncode == 3, (r.returncode, err)
    assert "cannot write to the cache folder" in err and "--cache" in err, err
