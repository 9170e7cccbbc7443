"""The job fields of POST /jobs as command-line flags (the same names as
`tessera-worker render`'s), and the spec they make."""


def vec3(text):
    parts = text.split(",")
    if len(parts) != 3:
        raise ValueError("expected X,Y,Z")
    return [float(p) for p in parts]


def on_off(text):
    if text not in ("on", "off"):
        raise ValueError("expected on or off")
    return text == "on"


vec3.__name__ = "X,Y,Z"
on_off.__name__ = "on|off"

# (flag, job field, type, choices, help)
FIELDS = [
    ("--width", "width", int, None, "image width in pixels (default 512)"),
    ("--height", "height", int, None, "image height in pixels (default 512)"),
    ("--spp", "spp", int, None, "samples per pixel (default 64; the cap with --target-error)"),
    ("--target-error", "target_error", float, None, "stop each tile at this estimated relative MSE (e.g. 1e-3)"),
    ("--time-limit", "time_limit_s", float, None, "end the job, done, after this many seconds running"),
    ("--strategy", "strategy", str, ["mis", "bsdf", "light"], "sampling strategy (server default mis)"),
    ("--mis-heuristic", "mis_heuristic", str, ["balance", "power"], "MIS weights"),
    ("--sampler", "sampler", str, ["sobol", "independent"], "sample generator"),
    ("--seed", "seed", int, None, "changes every sample value"),
    ("--tile", "tile", int, None, "tile size in pixels (8-256; the image does not change)"),
    ("--priority", "priority", int, None, "higher runs first; FIFO within a priority"),
    ("--max-depth", "max_depth", int, None, "path-length safety net"),
    ("--rr-depth", "rr_depth", int, None, "vertices before Russian roulette starts"),
    ("--light-units", "light_units", str, ["photometric", "watts"], "how KHR_lights_punctual intensities are read"),
    ("--light-sampler", "light_sampler", str, ["power", "tree"], "how a light is chosen for next-event estimation"),
    ("--triangle-sampling", "triangle_sampling", str, ["area", "solid_angle", "auto"], "how an emissive triangle is sampled"),
    ("--mis-compensation", "mis_compensation", on_off, None, "MIS compensation of probes (on|off)"),
    ("--mis-allocation", "mis_allocation", str, ["even", "adaptive"], "light samples at every vertex, or per block from a pilot"),
    ("--probe-mapping", "probe_mapping", str, ["latlong", "angular"], "probe parameterisation (default by aspect)"),
    ("--probe-rotation", "probe_rotation_deg", float, None, "probe rotation about +Y in degrees"),
    ("--probe-intensity", "probe_intensity", float, None, "probe radiance scale"),
]
CAMERA = [
    ("--camera-position", "position", vec3),
    ("--camera-look-at", "look_at", vec3),
    ("--camera-up", "up", vec3),
    ("--camera-yfov", "yfov_deg", float),
]
DEFAULTS = {"width": 512, "height": 512, "spp": 64}


def add_arguments(parser):
    group = parser.add_argument_group("job fields (as in POST /api/v1/jobs)")
    for flag, field, kind, choices, text in FIELDS:
        metavar = None if choices else {int: "N", float: "X"}.get(kind, kind.__name__)
        group.add_argument(flag, dest="job_" + field, type=kind, choices=choices, metavar=metavar, help=text)
    for flag, field, kind in CAMERA:
        group.add_argument(flag, dest="camera_" + field, type=kind, metavar="DEG" if kind is float else "X,Y,Z",
                           help="a pinhole camera instead of the scene's" if field == "position" else None)


def spec_from(args, scene, probe):
    spec = {"scene": scene}
    if probe:
        spec["probe"] = probe
    for _, field, _, _, _ in FIELDS:
        value = getattr(args, "job_" + field)
        if value is not None:
            spec[field] = value
    for field, value in DEFAULTS.items():
        spec.setdefault(field, value)
    camera = {field: getattr(args, "camera_" + field) for _, field, _ in CAMERA
              if getattr(args, "camera_" + field) is not None}
    if camera:
        spec["camera"] = camera
    return spec
