"""The commands of `tessera`: submit, watch, get, jobs, cancel, workers."""
import argparse
import json
import os
import sys

from . import assets, job_fields
from .events import TERMINAL, job_events
from .http import DEFAULT_SERVER, ApiError, Client, quote, read_token
from .progress import Display

EXIT_FAILED = 1   # an error answer, or a watched job that failed or was canceled
EXIT_USAGE = 2    # argparse's own


def say(text):
    print(text, file=sys.stderr, flush=True)


def client_of(args):
    return Client(args.server, read_token(args.token_file))


def watch(client, job_id, out=sys.stdout):
    """Follows a job to its end; the exit status: 0 done, 1 failed or canceled."""
    job = client.json("GET", "/jobs/" + quote(job_id))
    display = Display(out, out.isatty(), job["width"] * job["height"])
    if job["state"] in TERMINAL:
        display.end(job["state"], {"elapsed_s": job["elapsed_s"], "samples_per_pixel": job["samples_done"],
                                   "error": job.get("error")})
        return 0 if job["state"] == "done" else EXIT_FAILED
    for event, data in job_events(client, job_id):
        if event == "progress":
            display.progress(data)
        elif event in TERMINAL:
            display.end(event, data)
            return 0 if event == "done" else EXIT_FAILED
    job = client.json("GET", "/jobs/" + quote(job_id))
    display.end(job["state"], {"elapsed_s": job["elapsed_s"], "samples_per_pixel": job["samples_done"]})
    return 0 if job["state"] == "done" else EXIT_FAILED


def cmd_submit(args):
    client = client_of(args)
    scene = assets.ensure_scene(client, args.scene, say)
    probe = assets.ensure_probe(client, args.probe, say) if args.probe else None
    job = client.json("POST", "/jobs", job_fields.spec_from(args, scene, probe))
    print(job["id"], flush=True)
    say("job %s: %s, %dx%d @ %d spp; watch it at %s/?job=%s" % (
        job["id"], job["state"], job["width"], job["height"], job["spp"], client.server, job["id"]))
    return watch(client, job["id"]) if args.watch else 0


def cmd_watch(args):
    return watch(client_of(args), args.job)


def cmd_get(args):
    ext = os.path.splitext(args.output)[1].lower()
    if ext not in (".exr", ".png"):
        raise ApiError(None, "usage", "-o must name a .exr or .png file, not %r" % args.output)
    path = "/jobs/%s/image%s" % (quote(args.job), ext)
    if ext == ".png" and args.exposure:
        path += "?exposure=%g" % args.exposure
    data = client_of(args).bytes("GET", path)
    tmp = args.output + ".part"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, args.output)
    say("%s: %d bytes" % (args.output, len(data)))
    return 0


def table(rows, header):
    widths = [max(len(str(r[i])) for r in [header] + rows) for i in range(len(header))]
    for r in [header] + rows:
        print("  ".join(str(v).ljust(w) for v, w in zip(r, widths)).rstrip())


def cmd_jobs(args):
    jobs = client_of(args).json("GET", "/jobs")["jobs"]
    if args.json:
        print(json.dumps(jobs, indent=1))
        return 0
    rows = [[j["id"], j["state"], "%d/%d" % (j["samples_done"], j["spp"]), "%dx%d" % (j["width"], j["height"]),
             j["strategy"], j["priority"], "%.1f s" % j["elapsed_s"], j.get("error") or ""] for j in jobs]
    table(rows, ["JOB", "STATE", "SPP", "SIZE", "STRATEGY", "PRIORITY", "TIME", "ERROR"])
    return 0


def cmd_cancel(args):
    job = client_of(args).json("DELETE", "/jobs/" + quote(args.job))
    print("%s %s" % (job["id"], job["state"]))
    return 0


def cmd_workers(args):
    answer = client_of(args).json("GET", "/workers")
    if args.json:
        print(json.dumps(answer, indent=1))
        return 0
    print("queue: %s%s" % (answer["queue"], " (%s)" % answer["queue_url"] if answer.get("queue_url") else ""))
    rows = [[w["id"], w["host"], w["pid"], w["threads"], "yes" if w["alive"] else "no",
             "%.1f s" % w["seconds_since_heartbeat"], w["tasks_held"], w["tasks_done"], w["restarts"],
             w["busy_task"] or "-"] for w in answer["workers"]]
    table(rows, ["WORKER", "HOST", "PID", "THREADS", "ALIVE", "HEARTBEAT", "HELD", "DONE", "RESTARTS", "TASK"])
    return 0


def parser():
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--server", default=argparse.SUPPRESS,
                        help="server URL (default $TESSERA_SERVER or %s)" % DEFAULT_SERVER)
    common.add_argument("--token-file", default=argparse.SUPPRESS,
                        help="file holding the bearer token (default $TESSERA_TOKEN)")
    p = argparse.ArgumentParser(prog="tessera", parents=[common],
                                description="Command-line client of a Tessera render server.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser("submit", parents=[common], help="upload what the server lacks and submit a job")
    s.add_argument("scene", metavar="SCENE", help=".glb or .gltf (its files beside it), or a scene id")
    s.add_argument("--probe", metavar="P", help=".hdr, .exr or .pfm environment, or a probe id")
    s.add_argument("--watch", action="store_true", help="follow the job to its end (exit 1 unless done)")
    job_fields.add_arguments(s)
    s.set_defaults(run=cmd_submit)

    w = sub.add_parser("watch", parents=[common], help="follow a job: spp, error estimate, ETA")
    w.add_argument("job", metavar="JOB")
    w.set_defaults(run=cmd_watch)

    g = sub.add_parser("get", parents=[common], help="download a job's image (so far)")
    g.add_argument("job", metavar="JOB")
    g.add_argument("-o", "--output", required=True, metavar="OUT.exr|OUT.png")
    g.add_argument("--exposure", type=float, default=0.0, metavar="EV", help="PNG only: scale by 2^EV")
    g.set_defaults(run=cmd_get)

    j = sub.add_parser("jobs", parents=[common], help="list the jobs")
    j.add_argument("--json", action="store_true", help="the server's answer as JSON")
    j.set_defaults(run=cmd_jobs)

    c = sub.add_parser("cancel", parents=[common], help="cancel a job")
    c.add_argument("job", metavar="JOB")
    c.set_defaults(run=cmd_cancel)

    k = sub.add_parser("workers", parents=[common], help="list the workers")
    k.add_argument("--json", action="store_true", help="the server's answer as JSON")
    k.set_defaults(run=cmd_workers)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    args.server = getattr(args, "server", None)
    args.token_file = getattr(args, "token_file", None)
    try:
        return args.run(args)
    except ApiError as e:
        say("tessera: " + str(e))
        return EXIT_FAILED
    except OSError as e:
        say("tessera: %s: %s" % (e.filename or "", e.strerror))
        return EXIT_FAILED
    except KeyboardInterrupt:
        return 130
