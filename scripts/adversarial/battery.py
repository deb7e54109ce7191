#!/usr/bin/env python3
"""Adversarial battery of the `snwfc` command-line program (Python 3 standard library only).

Re-counts, as a new user and an adversary would, four classes of behaviour of the CLI against
the project's contract (README "Reliability"):

  bad-input   a bad config value, flag, missing argument, unknown key, NaN/inf/negative/huge
              value, wrong type, line break in --set, --max-memory garbage...: exit code 2,
              exactly one line on stderr naming the parameter, no "panicked", no output folder
              created (or an existing one's files untouched).
  runtime     a failure while running (unwritable or occupied output paths, a config that is a
              directory or gone, a cache path that cannot be written, a file-size limit that
              makes writes fail, a sweep whose cases fail...): exit code 1 (or 2 for a refusal
              before any compute), one line, old files of an existing folder byte-identical.
  corruption  the SCC calibration cache (and the apodizer/aberration caches beside it)
              corrupted in many ways, plus a sweep's finished case folders: the run recomputes
              (outputs equal to a clean run's bytes, timestamps/wall times masked) or fails
              cleanly (exit 1, one line); never a silent use.
  kill        a run killed (SIGKILL/SIGTERM) at several moments: the same command again
              succeeds, leaves no temporary files and gives the bytes of an uninterrupted run
              (FITS DATE cards and summary.json wall-time fields masked).

Usage:  python3 scripts/adversarial/battery.py [--bin PATH] [--report PATH] [--only CLASS,...]
                                                [--keep]
Everything runs under a fresh temporary directory (removed at the end unless --keep). The
commands in the report write that directory as $T and the binary as given by --bin.
"""

import argparse
import hashlib
import json
import os
import re
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
CONFIGS = os.path.join(REPO, "configs")

BIN = "/tmp/snwfc-battery"
T = None  # the temporary root
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
CASES = []  # every case's record, in order
CLEAN_REF = ""  # the shell line that makes the corruption class's clean SCC folder


# ----------------------------------------------------------------------------------------------
# helpers


def shq(a):
    """Shell quoting that keeps line breaks readable ($'...')."""
    a = str(a)
    if "\n" in a or "\t" in a or "\r" in a:
        return "$'" + a.replace("\\", "\\\\").replace("'", "\\'").replace("\n", "\\n").replace(
            "\t", "\\t").replace("\r", "\\r") + "'"
    return shlex.quote(a)


def render(args):
    """A command as the report shows it: the temporary root as $T."""
    out = []
    for a in args:
        s = shq(a)
        if T:
            s = s.replace(T, "$T")
        out.append(s)
    return " ".join(out)


def rel(p):
    return p.replace(T, "$T") if T else p


def run(args, timeout=60, preexec=None, cwd=None):
    """Runs a command: (rc, stdout, stderr, seconds). rc -1000 on a timeout."""
    t0 = time.monotonic()
    try:
        p = subprocess.run(args, capture_output=True, timeout=timeout, preexec_fn=preexec,
                           cwd=cwd or T)
        rc, out, err = p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired as e:
        rc, out, err = -1000, e.stdout or b"", (e.stderr or b"") + b"\n[battery: timed out]"
    return rc, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), \
        time.monotonic() - t0


def lines_of(err):
    return [l for l in err.rstrip("\n").split("\n")] if err.strip() else []


def first_line(err):
    ls = lines_of(err)
    return ls[0] if ls else ""


def mkdirs(p):
    os.makedirs(p, exist_ok=True)
    return p


def write(p, data):
    mkdirs(os.path.dirname(p))
    with open(p, "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)
    return p


def read(p):
    with open(p, "rb") as f:
        return f.read()


def rmtree(p):
    if os.path.islink(p) or os.path.isfile(p):
        os.remove(p)
        return
    if not os.path.exists(p):
        return
    for d, ds, fs in os.walk(p):
        for x in ds + fs:
            try:
                os.chmod(os.path.join(d, x), 0o755, follow_symlinks=False)
            except (OSError, NotImplementedError):
                pass
    shutil.rmtree(p, ignore_errors=True)


TIMING = re.compile(r"(_s|_seconds)$")


def mask_json(v):
    """Drops wall-time fields (a key ending in _s or _seconds, the project's own rule for
    sweeps) and the SCC's `cache` status line (it names the folder and says reused/computed)."""
    if isinstance(v, dict):
        return {k: mask_json(x) for k, x in sorted(v.items())
                if not TIMING.search(k) and k != "cache"}
    if isinstance(v, list):
        return [mask_json(x) for x in v]
    return v


def masked(path, data):
    """The bytes of a file with what may differ between identical runs masked: the FITS DATE
    card and the CHECKSUM card (it covers the header, DATE included; DATASUM stays),
    summary.json's wall times."""
    name = os.path.basename(path)
    if name.endswith(".fits"):
        b = bytearray(data)
        for i in range(0, len(b) - 79, 80):
            if b[i:i + 10] in (b"DATE    = ", b"CHECKSUM= "):
                b[i:i + 80] = bytes(b[i:i + 10]) + b"'masked'".ljust(70)
        return bytes(b)
    if name == "summary.json":
        try:
            return json.dumps(mask_json(json.loads(data)), sort_keys=True).encode()
        except ValueError:
            return data
    return data


def snapshot(root, mask=False):
    """{relative path: kind and digest} of everything under root (root itself as '.')."""
    snap = {}
    if not os.path.lexists(root):
        return None
    if os.path.islink(root) or not os.path.isdir(root):
        return {".": describe(root, mask)}
    for d, ds, fs in os.walk(root):
        for x in ds + fs:
            p = os.path.join(d, x)
            snap[os.path.relpath(p, root)] = describe(p, mask)
    return snap


def describe(p, mask):
    if os.path.islink(p):
        return "link:" + os.readlink(p)
    if os.path.isdir(p):
        return "dir"
    try:
        data = read(p)
    except OSError as e:
        return "unreadable:" + e.strerror
    if mask:
        data = masked(p, data)
    return "file:%d:%s" % (len(data), hashlib.sha256(data).hexdigest()[:16])


def diff_snap(a, b):
    """A short description of how snapshot b differs from a ('' when equal)."""
    if a == b:
        return ""
    if a is None or b is None:
        return "exists before: %s, after: %s" % (a is not None, b is not None)
    parts = []
    gone = sorted(set(a) - set(b))
    new = sorted(set(b) - set(a))
    changed = sorted(k for k in set(a) & set(b) if a[k] != b[k])
    if gone:
        parts.append("removed: " + ", ".join(gone[:6]) + (" ..." if len(gone) > 6 else ""))
    if new:
        parts.append("new: " + ", ".join(new[:6]) + (" ..." if len(new) > 6 else ""))
    if changed:
        parts.append("changed: " + ", ".join(changed[:6]) + (" ..." if len(changed) > 6 else ""))
    return "; ".join(parts)


TMP_NAME = re.compile(r"\.tmp|\.part|~$|\.swp$")


def temporaries(root):
    found = []
    if not os.path.isdir(root):
        return found
    for d, ds, fs in os.walk(root):
        for x in ds + fs:
            if TMP_NAME.search(x):
                found.append(os.path.relpath(os.path.join(d, x), root))
    return sorted(found)


def record(cls, cmd, what, expected, rc, err, ok, notes="", repro=None, finding=None):
    CASES.append(dict(cls=cls, cmd=cmd, what=what, expected=expected, rc=rc,
                      err=rel(first_line(err)), ok=None if ok is None else bool(ok), notes=notes,
                      repro=repro or [], finding=finding))
    mark = "ok  " if ok else ("INCO" if ok is None else "FAIL")
    print("[%s] %-10s rc=%-5s %s :: %s" % (mark, cls, rc, what[:70], first_line(err)[:100]),
          flush=True)


def one_line_checks(rc, err, allowed_rc):
    """The checks shared by every refusal/failure: exit code, one line, no panic."""
    why = []
    if rc not in allowed_rc:
        why.append("exit code %s, expected %s" % (rc, "/".join(map(str, sorted(allowed_rc)))))
    n = len(lines_of(err))
    if n != 1:
        why.append("%d lines on stderr, expected 1" % n)
    if "panicked" in err or "RUST_BACKTRACE" in err:
        why.append("panic text on stderr")
    return why


def limit_file_size(nbytes):
    """preexec_fn: RLIMIT_FSIZE (writes past it fail with EFBIG) with SIGXFSZ ignored (an
    ignored signal stays ignored across exec), a disk that is full for this process."""
    def f():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return f


def limit_address_space(nbytes):
    def f():
        resource.setrlimit(resource.RLIMIT_AS, (nbytes, nbytes))
    return f


# ----------------------------------------------------------------------------------------------
# the small, fast runs of each subcommand


def cfg(name):
    return os.path.join(T, "configs", name)


def small(sub):
    """--config and --set of a fast run of `sub` (well under a second)."""
    return {
        "psf": ["--config", cfg("psf-clear.toml"), "--set", "image_size=64",
                "--set", "beam_ratio=4", "--set", "supersampling=1"],
        "null": ["--config", cfg("airy-ring.toml"), "--set", "image_size=256",
                 "--set", "supersampling=2"],
        "lab": ["--config", cfg("lab.toml"), "--set", "camera.pupil_pixels=32"],
        "slopes": ["--config", cfg("slopes-lab.toml")],
        "coronagraph": ["--config", cfg("gpi-aplc.toml"), "--set", "pupil_pixels=64",
                        "--set", "image_size=256", "--set", "supersampling=2",
                        "--set", "contrast.max_radius_lambda_d=20"],
        "vortex": ["--config", cfg("gpi-vortex.toml"), "--set", "pupil_pixels=64",
                   "--set", "image_size=256", "--set", "supersampling=2",
                   "--set", "contrast.max_radius_lambda_d=20"],
        "scc": ["--config", cfg("scc-small.toml")],
    }[sub]


def subname(sub):
    return "coronagraph" if sub == "vortex" else sub


SENTINELS = {
    "keep.txt": b"old data of an earlier run\n",
    "summary.json": b'{"old": true}\n',
    "old.fits": b"SIMPLE  =                    T".ljust(2880, b" "),
}


def make_existing(folder):
    rmtree(folder)
    for k, v in SENTINELS.items():
        write(os.path.join(folder, k), v)
    return snapshot(folder)


SMALL_SWEEP = """experiment = "psf"
metrics = ["peak", "total_power"]

[base]
image_size = 96
beam_ratio = 4.0
supersampling = 1
wavelength_m = 1.65e-6
view_half_width_lambda_d = 8.0

[[base.sine_waves]]
amplitude_rad = 0.1
angle_deg = 0.0
cpa = 4.0
phase_rad = 0.0
"""

SWEEP_PARAMS = """
[[parameter]]
key = "supersampling"
values = [1, 2]

[[parameter]]
key = "beam_ratio"
range = { start = 2.0, stop = 8.0, step = 2.0 }
"""


# ----------------------------------------------------------------------------------------------
# class 1: bad input

BAD_N = [0]


def bad(what, args, names, config_text=None, sub=None, exists=None, allowed=(2,),
        timeout=30, use_out=True):
    """One bad-input case. `args` follow the binary; `{cfg}` in them is the path of a config
    written from `config_text`; `{out}` the output folder. `names`: one of these must be on the
    stderr line (case-insensitive)."""
    BAD_N[0] += 1
    n = BAD_N[0]
    if exists is None:
        exists = n % 2 == 0  # every other case into an existing folder of old files
    out = os.path.join(T, "bad", "out-%03d" % n)
    rmtree(out)
    repro = []
    cfgp = None
    if config_text is not None:
        cfgp = os.path.join(T, "bad", "input-%03d.toml" % n)
        write(cfgp, config_text)
        if isinstance(config_text, bytes):
            repro.append("printf %s > %s" % (shq(repr(config_text)), rel(cfgp))
                         + "   # bytes as Python repr")
        else:
            repro.append("cat > %s <<'EOF'\n%sEOF" % (rel(cfgp), config_text
                                                       if config_text.endswith("\n")
                                                       else config_text + "\n"))
    full = [BIN] + [a.replace("{cfg}", cfgp or "").replace("{out}", out) for a in args]
    before = None
    if use_out and exists:
        before = make_existing(out)
        repro.append("mkdir -p %s && printf 'old data of an earlier run\\n' > %s/keep.txt"
                     " && printf '{\"old\": true}\\n' > %s/summary.json"
                     % (rel(out), rel(out), rel(out)))
    rc, so, err, dt = run(full, timeout=timeout)
    why = one_line_checks(rc, err, set(allowed))
    low = err.lower()
    if names and not any(x.lower() in low for x in names):
        why.append("stderr does not name %s" % " / ".join(names))
    if use_out:
        after = snapshot(out)
        if exists:
            d = diff_snap(before, after)
            if d:
                why.append("existing output folder changed (%s)" % d)
        elif after is not None:
            why.append("output folder created (%d entries)" % len(after))
    exp = "exit %s, 1 line naming %s, %s" % ("/".join(map(str, allowed)), names[0] if names
                                               else "-", "old files untouched" if exists
                                               else "no folder")
    record("bad-input", render(full), what + (" [existing folder]" if use_out and exists
                                              else ""), exp, rc, err, not why,
           "; ".join(why), repro)
    if use_out:
        rmtree(out)


def battery_bad_input():
    # The top-level CLI.
    missing_sub = ["<COMMAND>", "a subcommand", "subcommand is required", "requires a subcommand",
                   "missing subcommand"]
    bad("no subcommand at all", [], missing_sub, use_out=False)
    bad("unknown subcommand", ["bounds"], ["bounds"], use_out=False)
    bad("config with no subcommand", ["config"], missing_sub + ["print, table"],
        use_out=False)
    bad("config print of an unknown preset", ["config", "print", "nope"], ["nope"],
        use_out=False)
    bad("config print without its name", ["config", "print"], ["name", "NAME", "<"],
        use_out=False)
    # Flags and arguments (psf).
    P = small("psf")
    bad("psf without --config", ["psf", "--out", "{out}", "--quiet"], ["--config"])
    bad("psf without --out", ["psf"] + P + ["--quiet"], ["--out"], use_out=False)
    bad("psf unknown flag", ["psf"] + P + ["--out", "{out}", "--quiet", "--frobnicate"],
        ["--frobnicate"])
    bad("psf --config with no value", ["psf", "--out", "{out}", "--quiet", "--config"],
        ["--config"])
    bad("psf stray positional argument", ["psf"] + P + ["--out", "{out}", "--quiet", "extra"],
        ["extra"])
    bad("psf --out given twice", ["psf"] + P + ["--out", "{out}", "--out", "{out}",
                                               "--quiet"], ["--out"])
    bad("psf --quiet=yes", ["psf"] + P + ["--out", "{out}", "--quiet=yes"], ["--quiet"])
    bad("psf --config of a missing file", ["psf", "--config", os.path.join(T, "nope.toml"),
                                           "--out", "{out}", "--quiet"], ["nope.toml"])
    bad("psf --config ''", ["psf", "--config", "", "--out", "{out}", "--quiet"],
        ["config"])
    bad("psf --out ''", ["psf"] + P + ["--out", "", "--quiet"], ["--out", "output"],
        use_out=False)
    # --set syntax.
    bad("--set with an embedded line break", ["psf"] + P + [
        "--set", "image_size=64\nbeam_ratio=2", "--out", "{out}", "--quiet"], ["--set"])
    bad("--set with a CR line break", ["psf"] + P + [
        "--set", "image_size=64\rbeam_ratio=2", "--out", "{out}", "--quiet"], ["--set"])
    bad("--set without '='", ["psf"] + P + ["--set", "image_size", "--out", "{out}",
                                            "--quiet"], ["--set", "image_size"])
    bad("--set with an empty key", ["psf"] + P + ["--set", "=5", "--out", "{out}",
                                                  "--quiet"], ["--set"])
    bad("--set of an unknown key", ["psf"] + P + ["--set", "foo.bar=1", "--out", "{out}",
                                                  "--quiet"], ["foo"])
    bad("--set into a scalar (image_size.x=1)", ["psf"] + P + [
        "--set", "image_size.x=1", "--out", "{out}", "--quiet"], ["image_size"])
    bad("--set key with a space", ["psf"] + P + ["--set", "image size=64", "--out", "{out}",
                                                 "--quiet"], ["image size", "image"])
    bad("--set with an empty value", ["psf"] + P + ["--set", "image_size=", "--out", "{out}",
                                                    "--quiet"], ["image_size"])
    # psf values.
    def pset(what, kv, names, **kw):
        bad("psf " + what, ["psf"] + P + ["--set", kv, "--out", "{out}", "--quiet"], names,
            **kw)
    pset("image_size wrong type (string)", "image_size=big", ["image_size"])
    pset("image_size float", "image_size=64.5", ["image_size"])
    pset("image_size negative", "image_size=-64", ["image_size"])
    pset("image_size zero", "image_size=0", ["image_size"])
    pset("image_size over the range", "image_size=8193", ["image_size"])
    pset("image_size beyond i64", "image_size=99999999999999999999", ["image_size"])
    pset("image_size 1e300", "image_size=1e300", ["image_size"])
    pset("image_size an array", "image_size=[64]", ["image_size"])
    pset("beam_ratio NaN", "beam_ratio=nan", ["beam_ratio"])
    pset("beam_ratio inf", "beam_ratio=inf", ["beam_ratio"])
    pset("beam_ratio not dividing image_size", "beam_ratio=3", ["beam_ratio"])
    pset("beam_ratio under 2", "beam_ratio=1", ["beam_ratio"])
    pset("wavelength_m negative", "wavelength_m=-1e-6", ["wavelength_m"])
    pset("wavelength_m zero", "wavelength_m=0.0", ["wavelength_m"])
    pset("wavelength_m NaN", "wavelength_m=nan", ["wavelength_m"])
    pset("wavelength_m -inf", "wavelength_m=-inf", ["wavelength_m"])
    pset("supersampling 65", "supersampling=65", ["supersampling"])
    pset("view_half_width_lambda_d zero", "view_half_width_lambda_d=0.0",
         ["view_half_width_lambda_d"])
    pset("origin unknown", "origin=middle", ["origin"])
    pset("bandpass.fractional_width 2", "bandpass.fractional_width=2.0",
         ["fractional_width"])
    pset("bandpass.samples 0", "bandpass.samples=0", ["samples"])
    pset("bandpass.samples 1002", "bandpass.samples=1002", ["samples"])
    pset("sine wave amplitude NaN",
         "sine_waves=[{amplitude_rad=nan, angle_deg=0.0, cpa=4.0, phase_rad=0.0}]",
         ["amplitude_rad"])
    pset("sine wave angle inf",
         "sine_waves=[{amplitude_rad=0.1, angle_deg=inf, cpa=4.0, phase_rad=0.0}]",
         ["angle_deg"])
    pset("sine wave phase -inf",
         "sine_waves=[{amplitude_rad=0.1, angle_deg=0.0, cpa=4.0, phase_rad=-inf}]",
         ["phase_rad"])
    pset("sine wave cpa 1e9 (far past the pupil's Nyquist)",
         "sine_waves=[{amplitude_rad=0.1, angle_deg=0.0, cpa=1e9, phase_rad=0.0}]", ["cpa"])
    pset("sine wave missing fields", "sine_waves=[{amplitude_rad=0.1}]",
         ["angle_deg", "cpa", "phase_rad", "missing"])
    pset("sine wave unknown field",
         "sine_waves=[{amplitude_rad=0.1, angle_deg=0.0, cpa=4.0, phase_rad=0.0, colour=1}]",
         ["colour"])
    pset("sine_waves wrong type", "sine_waves=5", ["sine_waves"])
    # --max-memory.
    for v in ["12Q", "-5", "", "NaN", "1.5G", "0", "99999999999999999999999T", "G",
              "512MB", "1e9"]:
        bad("psf --max-memory %r" % v, ["psf"] + P + ["--max-memory", v, "--out", "{out}",
                                                       "--quiet"], ["--max-memory"])
    bad("psf --max-memory 1K (refusal: the estimate is larger)",
        ["psf"] + P + ["--max-memory", "1K", "--out", "{out}", "--quiet"],
        ["--max-memory", "image_size"])
    bad("psf at 8192 px under --max-memory 100M",
        ["psf"] + P + ["--set", "image_size=8192", "--max-memory", "100M", "--out", "{out}",
                       "--quiet"], ["--max-memory", "image_size"])
    # --vmin / --vmax.
    def vm(what, extra, names, sub="psf"):
        bad("%s %s" % (sub, what), [subname(sub)] + small(sub) + extra +
            ["--out", "{out}", "--quiet"], names)
    vm("--vmin without --vmax", ["--vmin", "1e-8"], ["--vmax"])
    vm("--vmax without --vmin", ["--vmax", "1"], ["--vmin"])
    vm("--vmin above --vmax", ["--vmin", "10", "--vmax", "1"], ["--vmin"])
    vm("--vmin equal to --vmax", ["--vmin", "1e-3", "--vmax", "1e-3"], ["--vmin"])
    vm("--vmin negative on a log scale", ["--vmin", "-1", "--vmax", "1"], ["--vmin"])
    vm("--vmin NaN", ["--vmin", "nan", "--vmax", "1"], ["--vmin"])
    vm("--vmin not a number", ["--vmin", "abc", "--vmax", "1"], ["--vmin"])
    vm("--vmin/--vmax inf", ["--vmin", "inf", "--vmax", "inf"], ["--vmin", "--vmax"])
    vm("--vmax inf", ["--vmin", "1e-9", "--vmax", "inf"], ["--vmax"], sub="null")
    vm("--vmin 0 on a log scale", ["--vmin", "0", "--vmax", "1"], ["--vmin"], sub="scc")
    # Config files (psf).
    psf_text = read(cfg("psf-clear.toml")).decode()
    def pfile(what, text, names):
        bad("psf config " + what, ["psf", "--config", "{cfg}", "--out", "{out}", "--quiet"],
            names, config_text=text)
    pfile("TOML syntax error", "image_size = = 64\n", ["line", "config", "input-"])
    pfile("not UTF-8", b"image_size = 64\nwavelength_m = \xff\xfe\n", ["utf", "config",
                                                                         "input-"])
    pfile("duplicate key", "image_size = 64\nimage_size = 128\n", ["image_size"])
    pfile("unknown top-level key", "imagesize = 64\n", ["imagesize"])
    pfile("table where a number goes", "[image_size]\nx = 1\n", ["image_size"])
    pfile("unknown table", psf_text.replace("image_size = 2048", "image_size = 64")
          + "\n[bogus]\nx = 1\n", ["bogus"])
    # null.
    N = small("null")
    def nset(what, kv, names):
        bad("null " + what, ["null"] + N + ["--set", kv, "--out", "{out}", "--quiet"], names)
    nset("spot.amplitude_rad 3.5", "spot.amplitude_rad=3.5", ["spot.amplitude_rad"])
    nset("spot.cpa negative", "spot.cpa=-1.0", ["spot.cpa"])
    nset("spot.cpa at pupil/4", "spot.cpa=16.0", ["spot.cpa"])
    nset("speckle.angle_deg NaN", "speckle.angle_deg=nan", ["angle_deg"])
    nset("scan.phase_points 2", "scan.phase_points=2", ["phase_points"])
    nset("scan.fudge_min above fudge_max", "scan.fudge_min=3.0", ["fudge_min", "fudge_max"])
    nset("scan.tolerance 1", "scan.tolerance=1.0", ["tolerance"])
    nset("scan.max_alternations 1001", "scan.max_alternations=1001", ["max_alternations"])
    nset("scan.curve_points 100001", "scan.curve_points=100001", ["curve_points"])
    nset("disc_radius_lambda_d 0", "disc_radius_lambda_d=0.0", ["disc_radius_lambda_d"])
    nset("side unknown", "side=both", ["side"])
    nset("figure_of_merit unknown", "figure_of_merit=max", ["figure_of_merit"])
    nset("initial_amplitude unknown", "initial_amplitude=eq2", ["initial_amplitude"])
    nset("case wrong type", "case=5", ["case"])
    nset("spot a number", "spot=3", ["spot"])
    nset("spot unknown field", "spot.colour=1", ["colour"])
    # lab.
    L = small("lab")
    def lset(what, kv, names):
        bad("lab " + what, ["lab"] + L + ["--set", kv, "--out", "{out}", "--quiet"], names)
    lset("camera.pupil_pixels 8", "camera.pupil_pixels=8", ["pupil_pixels"])
    lset("camera.pupil_pixels 1025", "camera.pupil_pixels=1025", ["pupil_pixels"])
    lset("camera.beam_ratio float", "camera.beam_ratio=2.5", ["beam_ratio"])
    lset("camera.flux_photons 0", "camera.flux_photons=0.0", ["flux_photons"])
    lset("camera.read_noise_e negative", "camera.read_noise_e=-1.0", ["read_noise_e"])
    lset("camera.calibration_frames 0", "camera.calibration_frames=0", ["calibration_frames"])
    lset("dm.coupling 1", "dm.coupling=1.0", ["coupling"])
    lset("dm.actuators_across 0", "dm.actuators_across=0", ["actuators_across"])
    lset("dm.clip wrong type", "dm.clip=yes", ["clip"])
    lset("wfs.lattice_intervals odd", "wfs.lattice_intervals=3", ["lattice_intervals"])
    lset("wfs.used unknown", "wfs.used=all", ["used"])
    lset("loop.gain 2", "loop.gain=2.0", ["gain"])
    lset("loop.regularisation 1", "loop.regularisation=1.0", ["regularisation"])
    lset("loop.regularisation_kind unknown", "loop.regularisation_kind=ridge",
         ["regularisation_kind"])
    lset("seed negative", "seed=-1", ["seed"])
    lset("seed float", "seed=1.5", ["seed"])
    lset("wavelength_m 1e-3 (over 1e-4)", "wavelength_m=1e-3", ["wavelength_m"])
    lset("camera unknown field", "camera.gain=2.0", ["gain"])
    # slopes.
    S = small("slopes")
    def sset(what, kv, names):
        bad("slopes " + what, ["slopes"] + S + ["--set", kv, "--out", "{out}", "--quiet"],
            names)
    sset("subapertures_across 1", "subapertures_across=1", ["subapertures_across"])
    sset("lattice_intervals odd", "lattice_intervals=5", ["lattice_intervals"])
    sset("dm_actuators_across 129", "dm_actuators_across=129", ["dm_actuators_across"])
    sset("a wave at the DM's Nyquist",
         "waves=[{amplitude_rad=0.1, angle_deg=0.0, cpa=6.0, phase_rad=0.0}]", ["cpa"])
    sset("a wave amplitude inf",
         "waves=[{amplitude_rad=inf, angle_deg=0.0, cpa=2.0, phase_rad=0.0}]",
         ["amplitude_rad"])
    sset("used wrong type", "used=3", ["used"])
    # coronagraph.
    C = small("coronagraph")
    def cset(what, kv, names, extra=()):
        bad("coronagraph " + what, ["coronagraph"] + C + ["--set", kv] + list(extra) +
            ["--out", "{out}", "--quiet"], names)
    cset("pupil_pixels 7", "pupil_pixels=7", ["pupil_pixels"])
    cset("image_size under pupil_pixels", "image_size=32", ["image_size"])
    cset("lyot_pixels of the other parity", "lyot_pixels=65", ["lyot_pixels"])
    cset("focal mask diameter 0.5", "coronagraph.focal_mask.diameter_lambda_d=0.5",
         ["diameter_lambda_d"])
    cset("focal mask samples 1", "coronagraph.focal_mask.samples_per_lambda_d=1.0",
         ["samples_per_lambda_d"])
    cset("apodizer candidates 0", "coronagraph.apodizer.candidates=0", ["candidates"])
    cset("apodizer design unknown", "coronagraph.apodizer.design=magic", ["design"])
    cset("pupil unknown", "coronagraph.pupil=hubble", ["pupil"])
    cset("lyot stop kind unknown", "coronagraph.lyot_stop.kind=bogus", ["kind"])
    cset("aberrations.amplitude_rms 0.6", "aberrations.amplitude_rms=0.6", ["amplitude_rms"])
    cset("aberrations.exponent 1", "aberrations.exponent=1.0", ["exponent"])
    cset("aberrations.zernikes_removed 232", "aberrations.zernikes_removed=232",
         ["zernikes_removed"])
    cset("aberrations.rms_band unknown", "aberrations.rms_band=some", ["rms_band"])
    cset("aberrations.phase_rms_nm NaN", "aberrations.phase_rms_nm=nan", ["phase_rms_nm"])
    cset("kind unknown", "kind=apl", ["kind"])
    cset("precision f16", "precision=f16", ["precision"])
    cset("contrast.bin_width_lambda_d 0", "contrast.bin_width_lambda_d=0.0",
         ["bin_width_lambda_d"])
    cset("pupil 2048 / image 16384 under --max-memory 1G", "pupil_pixels=2048",
         ["--max-memory", "pupil_pixels", "image_size"],
         extra=["--set", "image_size=16384", "--set", "lyot_pixels=2048",
                "--max-memory", "1G"])
    bad("coronagraph vortex.charge 3", ["coronagraph"] + small("vortex") +
        ["--set", "vortex.charge=3", "--out", "{out}", "--quiet"], ["charge"])
    # scc.
    Q = small("scc")
    def qset(what, kv, names, extra=(), timeout=30):
        bad("scc " + what, ["scc"] + Q + ["--set", kv] + list(extra) +
            ["--out", "{out}", "--quiet"], names, timeout=timeout)
    qset("pupil_pixels 8", "pupil_pixels=8", ["pupil_pixels"])
    qset("image_size under 2 pupil_pixels", "image_size=100", ["image_size"])
    qset("n_actuators 3", "n_actuators=3", ["n_actuators"])
    qset("n_actuators over pupil_pixels/2", "n_actuators=64", ["n_actuators"])
    qset("control.gain 0", "control.gain=0.0", ["gain"])
    qset("control.gain 2.5", "control.gain=2.5", ["gain"])
    qset("control.iterations 21", "control.iterations=21", ["iterations"])
    qset("control.regularisation_parameter 1", "control.regularisation_parameter=1.0",
         ["regularisation_parameter"])
    qset("control.calibration unknown", "control.calibration=half", ["calibration"])
    qset("control.static_fraction 1.5", "control.static_fraction=1.5", ["static_fraction"])
    qset("phase_plate.cpa_factor 0.5", "phase_plate.cpa_factor=0.5", ["cpa_factor"])
    qset("dark_hole.side unknown", "dark_hole.side=middle", ["side"])
    qset("photon_noise.peak_photons 0.5", "photon_noise.peak_photons=0.5", ["peak_photons"])
    qset("cache.enabled wrong type", "cache.enabled=maybe", ["enabled"])
    qset("cache unknown key", "cache.unknown=1", ["unknown"])
    qset("cache.dir wrong type", "cache.dir=5", ["dir"])
    qset("aberrations.phase_rms_nm 501", "aberrations.phase_rms_nm=501.0", ["phase_rms_nm"])
    qset("segment piston on the GPI pupil", "aberrations.segment_piston_rms_m=1e-7",
         ["segment_piston_rms_m"])
    qset("contrast_estimator unknown", "contrast_estimator=mean", ["contrast_estimator"])
    qset("reference_hole.separation_d NaN", "reference_hole.separation_d=nan",
         ["separation_d"])
    qset("reference_hole.diameter_d negative", "reference_hole.diameter_d=-0.1",
         ["diameter_d"])
    qset("wavelength_m 1e-3", "wavelength_m=1e-3", ["wavelength_m"])
    qset("sweep.cpa_factors out of range", "sweep.cpa_factors=[0.4]", ["cpa_factor"])
    qset("bandpass.samples 0", "bandpass.samples=0", ["samples"])
    qset("paper-scale monster (1024 px pupil, 128 actuators, 4096 image)", "pupil_pixels=1024",
         ["memory", "pupil_pixels", "image_size", "n_actuators"],
         extra=["--set", "n_actuators=128", "--set", "image_size=4096"], timeout=60)
    bad("scc config unknown table", ["scc", "--config", "{cfg}", "--out", "{out}", "--quiet"],
        ["bogus"], config_text=read(cfg("scc-small.toml")).decode() + "\n[bogus]\nx = 1\n")
    # sweep.
    def spec(what, text, names, extra=(), exists=None):
        bad("sweep " + what, ["sweep", "--spec", "{cfg}", "--out", "{out}", "--quiet"] +
            list(extra), names, config_text=text, exists=exists)
    good = SMALL_SWEEP + SWEEP_PARAMS
    bad("sweep without --spec", ["sweep", "--out", "{out}", "--quiet"], ["--spec"])
    bad("sweep --spec of a missing file", ["sweep", "--spec", os.path.join(T, "none.toml"),
                                           "--out", "{out}", "--quiet"], ["none.toml"])
    spec("unknown experiment", good.replace('experiment = "psf"', 'experiment = "nope"'),
         ["experiment", "nope"])
    spec("unknown metric", good.replace('"total_power"', '"total_powr"'), ["total_powr"])
    spec("unknown parameter key", good.replace('key = "supersampling"', 'key = "foo"'),
         ["foo"])
    spec("two values giving the same case", good.replace("values = [1, 2]",
                                                         "values = [1, 1]"),
         ["supersampling"])
    spec("range step 0", good.replace("step = 2.0", "step = 0.0"), ["step", "beam_ratio"])
    spec("range stop below start", good.replace("stop = 8.0", "stop = -8.0"),
         ["stop", "beam_ratio", "range"])
    spec("a case out of bounds", good.replace("values = [1, 2]", "values = [1, 65]"),
         ["supersampling"])
    spec("unknown top-level key", "colour = 1\n" + good, ["colour"])
    spec("config of a missing file", good.replace("[base]", 'config = "missing.toml"\n[base]'),
         ["missing.toml"])
    spec("--shard 0/2", good, ["--shard"], extra=["--shard", "0/2"])
    spec("--shard 3/2", good, ["--shard"], extra=["--shard", "3/2"])
    spec("--shard abc", good, ["--shard"], extra=["--shard", "abc"])
    spec("--jobs 0", good, ["--jobs"], extra=["--jobs", "0"])
    spec("--jobs -1", good, ["--jobs"], extra=["--jobs", "-1"])
    spec("--max-memory 1K", good, ["--max-memory"], extra=["--max-memory", "1K"])
    spec("--max-memory garbage", good, ["--max-memory"], extra=["--max-memory", "lots"])
    spec("--case of no case", good, ["--case"], extra=["--case", "0123456789abcdef"])
    bad("sweep merge without folders", ["sweep", "merge"], ["DIRS", "dirs"], use_out=False)
    # reproduce.
    bad("reproduce --only of an unknown section", ["reproduce", "--only", "bogus", "--out",
                                                   "{out}", "--quiet"], ["bogus", "--only"])
    bad("reproduce --only ''", ["reproduce", "--only", "", "--out", "{out}", "--quiet"],
        ["--only"])
    bad("reproduce without --out", ["reproduce", "--fast", "--quiet"], ["--out"],
        use_out=False)
    bad("reproduce --update-readme with --fast (full run only)",
        ["reproduce", "--fast", "--update-readme", os.path.join(T, "README.md"), "--out",
         "{out}", "--quiet", "--only", "table1"], ["--update-readme", "--fast"])


# ----------------------------------------------------------------------------------------------
# class 2: failures at run time


def rt(what, args, expected_rc=(1,), protect=None, preexec=None, repro=None, timeout=60,
       extra_check=None, expected=None, out=None, fresh_no_folder=None):
    """One run-time failure: exit code in expected_rc, one line, no panic, and the snapshot of
    every path in `protect` byte-identical before/after."""
    before = {p: snapshot(p) for p in (protect or [])}
    rc, so, err, dt = run([BIN] + args, timeout=timeout, preexec=preexec)
    why = one_line_checks(rc, err, set(expected_rc)) if 0 not in expected_rc else []
    if 0 in expected_rc and rc not in expected_rc:
        why.append("exit code %s, expected %s" % (rc, "/".join(map(str, expected_rc))))
    if 0 in expected_rc and rc != 0:
        why += [w for w in one_line_checks(rc, err, set(expected_rc)) if "exit code" not in w]
    if "panicked" in err:
        if "panic text on stderr" not in why:
            why.append("panic text on stderr")
    for p, b in before.items():
        d = diff_snap(b, snapshot(p))
        if d:
            why.append("%s changed (%s)" % (rel(p), d))
        elif os.path.isdir(p) and temporaries(p):
            why.append("temporaries left in %s: %s" % (rel(p), ", ".join(temporaries(p))))
    if extra_check:
        why += extra_check(rc, so, err)
    exp = expected or ("exit %s, 1 line, old files intact" % "/".join(map(str, expected_rc)))
    record("runtime", render([BIN] + args), what, exp, rc, err, not why, "; ".join(why),
           repro)
    return rc, err


def battery_runtime():
    R = mkdirs(os.path.join(T, "rt"))
    P = small("psf")
    afile = write(os.path.join(R, "a-file"), "just a file\n")
    rt("psf --out is an existing regular file", ["psf"] + P + ["--out", afile, "--quiet"],
       protect=[afile], repro=["printf 'just a file\\n' > $T/rt/a-file"])
    rt("null --out below a regular file", ["null"] + small("null") +
       ["--out", os.path.join(afile, "sub"), "--quiet"], protect=[afile],
       repro=["printf 'just a file\\n' > $T/rt/a-file"])
    rt("lab --out in /proc (cannot be created)", ["lab"] + small("lab") +
       ["--out", "/proc/snwfc-battery-out", "--quiet"])
    rt("slopes --out is /dev/null (a device)", ["slopes"] + small("slopes") +
       ["--out", "/dev/null", "--quiet"])
    rt("coronagraph --out on the read-only /sys", ["coronagraph"] + small("coronagraph") +
       ["--out", "/sys/snwfc-battery-out", "--quiet"])
    dangling = os.path.join(R, "dangling")
    os.symlink(os.path.join(R, "no", "such", "place"), dangling)
    rt("psf --out is a dangling symlink into a missing folder", ["psf"] + P +
       ["--out", dangling, "--quiet"], expected_rc=(1, 0), protect=[dangling],
       repro=["ln -s $T/rt/no/such/place $T/rt/dangling"],
       expected="exit 1 one line (or 0), the link itself untouched")
    loop = os.path.join(R, "loop")
    os.symlink(loop, loop)
    rt("psf --out is a symlink loop", ["psf"] + P + ["--out", loop, "--quiet"],
       protect=[loop], repro=["ln -s $T/rt/loop $T/rt/loop"])
    rt("psf --out with a 300-character name", ["psf"] + P +
       ["--out", os.path.join(R, "x" * 300), "--quiet"], expected_rc=(1, 2))
    rt("reproduce --out is a regular file", ["reproduce", "--fast", "--only", "table1",
                                             "--out", afile, "--quiet"], protect=[afile],
       repro=["printf 'just a file\\n' > $T/rt/a-file"])
    # A config that is a directory, gone, a dangling link, a loop, unreadable.
    rt("psf --config is a directory", ["psf", "--config", R, "--out",
                                       os.path.join(R, "o-cfgdir"), "--quiet"],
       expected_rc=(1, 2))
    gone = write(os.path.join(R, "gone.toml"), read(cfg("psf-clear.toml")))
    link = os.path.join(R, "gone-link.toml")
    os.symlink(gone, link)
    os.remove(gone)
    rt("psf --config is a link to a config that disappeared", ["psf", "--config", link,
                                                               "--out", os.path.join(
                                                                   R, "o-gone"), "--quiet"],
       expected_rc=(1, 2), repro=["ln -s $T/rt/gone.toml $T/rt/gone-link.toml  # target removed"])
    cloop = os.path.join(R, "cfg-loop.toml")
    os.symlink(cloop, cloop)
    rt("psf --config is a symlink loop", ["psf", "--config", cloop, "--out",
                                          os.path.join(R, "o-cloop"), "--quiet"],
       expected_rc=(1, 2))
    locked = write(os.path.join(R, "locked.toml"), read(cfg("slopes-lab.toml")))
    os.chmod(locked, 0)
    if IS_ROOT:
        rc, so, err, dt = run([BIN, "slopes", "--config", locked, "--out",
                               os.path.join(R, "o-locked"), "--quiet"])
        record("runtime", render([BIN, "slopes", "--config", locked, "--out",
                                  os.path.join(R, "o-locked"), "--quiet"]),
               "slopes --config chmod 000 (running as root: the mode does not bite)",
               "as root: runs (exit 0); as a user: exit 2, 1 line", rc, err, rc == 0,
               "root bypasses the file mode: not a test of the unreadable path")
    else:
        rt("slopes --config chmod 000", ["slopes", "--config", locked, "--out",
                                         os.path.join(R, "o-locked"), "--quiet"],
           expected_rc=(1, 2))
    # An existing folder of an older run (a different config), then writes that fail.
    def older_psf(folder, amp="0.05"):
        rmtree(folder)
        rc, so, err, dt = run([BIN, "psf"] + P + ["--set", "sine_waves=[{amplitude_rad=%s, "
                                                  "angle_deg=0.0, cpa=4.0, phase_rad=0.0}]"
                                                  % amp, "--out", folder, "--quiet"])
        assert rc == 0, err
        write(os.path.join(folder, "keep.txt"), SENTINELS["keep.txt"])
    old_repro = ("%s psf %s --set 'sine_waves=[{amplitude_rad=0.05, angle_deg=0.0, cpa=4.0, "
                 "phase_rad=0.0}]' --out {out} --quiet && printf 'old data\\n' > {out}/keep.txt"
                 % (BIN, " ".join(render(P).split())))
    big = ["--set", "image_size=512"]
    f1 = os.path.join(R, "efbig")
    older_psf(f1)
    rt("psf into an older run's folder, writes failing (RLIMIT_FSIZE 1 MiB: a full disk)",
       ["psf"] + P + big + ["--out", f1, "--quiet"], protect=[f1],
       preexec=limit_file_size(1 << 20),
       repro=[old_repro.replace("{out}", "$T/rt/efbig"),
              "(ulimit -f 1024; trap '' XFSZ; <command>)   # SIGXFSZ ignored, writes get EFBIG"])
    f2 = os.path.join(R, "summary-dir")
    older_psf(f2)
    os.remove(os.path.join(f2, "summary.json"))
    mkdirs(os.path.join(f2, "summary.json"))
    rt("psf into an older run's folder whose summary.json is a directory",
       ["psf"] + P + ["--out", f2, "--quiet"], protect=[f2],
       repro=[old_repro.replace("{out}", "$T/rt/summary-dir"),
              "rm $T/rt/summary-dir/summary.json && mkdir $T/rt/summary-dir/summary.json"])
    f3 = os.path.join(R, "fits-dir")
    older_psf(f3)
    os.remove(os.path.join(f3, "psf.fits"))
    mkdirs(os.path.join(f3, "psf.fits", "inner"))
    rt("psf into an older run's folder whose psf.fits is a non-empty directory",
       ["psf"] + P + ["--out", f3, "--quiet"], protect=[f3],
       repro=[old_repro.replace("{out}", "$T/rt/fits-dir"),
              "rm $T/rt/fits-dir/psf.fits && mkdir -p $T/rt/fits-dir/psf.fits/inner"])
    # An output name that is a symlink to a file outside: never followed.
    f4 = os.path.join(R, "victim-folder")
    older_psf(f4)
    victim = write(os.path.join(R, "victim.txt"), "must not change\n")
    os.remove(os.path.join(f4, "summary.json"))
    os.symlink(victim, os.path.join(f4, "summary.json"))
    rt("psf into a folder whose summary.json is a symlink to a file outside (not followed)",
       ["psf"] + P + ["--out", f4, "--quiet"], expected_rc=(0,), protect=[victim],
       expected="exit 0; the link's target byte-identical",
       repro=["printf 'must not change\\n' > $T/rt/victim.txt",
              old_repro.replace("{out}", "$T/rt/victim-folder"),
              "ln -sf $T/rt/victim.txt $T/rt/victim-folder/summary.json"])
    if IS_ROOT:
        ro = os.path.join(R, "ro-folder")
        older_psf(ro)
        os.chmod(ro, 0o555)
        rc, so, err, dt = run([BIN, "psf"] + P + ["--out", ro, "--quiet"])
        os.chmod(ro, 0o755)
        record("runtime", render([BIN, "psf"] + P + ["--out", ro, "--quiet"]),
               "psf into a chmod 555 folder (running as root: the mode does not bite)",
               "as root: runs (exit 0); as a user: exit 1, 1 line", rc, err, rc == 0,
               "root bypasses the folder mode: not a test of the unwritable folder")
    # The SCC's cache where it cannot be written.
    Q = small("scc")
    rt("scc cache.dir is a regular file", ["scc"] + Q + ["--set", "cache.dir=" + afile,
                                                         "--out", os.path.join(R, "o-c1"),
                                                         "--quiet"], protect=[afile])
    rt("scc cache.dir in /proc", ["scc"] + Q + ["--set", "cache.dir=/proc/snwfc-cache",
                                                "--out", os.path.join(R, "o-c2"), "--quiet"])
    f5 = os.path.join(R, "scc-efbig")
    rmtree(f5)
    rc, so, err, dt = run([BIN, "scc"] + Q + ["--set", "aberrations.seed=4",
                                              "--set", "cache.enabled=false", "--out", f5,
                                              "--quiet"])
    assert rc == 0, err
    rt("scc into an older run's folder; the 4 MB calibration cache cannot be written "
       "(RLIMIT_FSIZE 2 MiB)", ["scc"] + Q + ["--out", f5, "--quiet"],
       preexec=limit_file_size(2 << 20), protect=[os.path.join(f5, "summary.json")],
       expected_rc=(1,), expected="exit 1, 1 line, the old summary.json intact",
       repro=["%s scc --config $T/configs/scc-small.toml --set aberrations.seed=4 --set "
              "cache.enabled=false --out $T/rt/scc-efbig --quiet" % BIN,
              "(ulimit -f 2048; trap '' XFSZ; <command>)"])
    # Sweeps.
    specp = write(os.path.join(R, "sweep.toml"), SMALL_SWEEP + SWEEP_PARAMS)
    s1 = os.path.join(R, "sw-cases-file")
    rmtree(s1)
    write(os.path.join(s1, "cases"), "not a folder\n")
    write(os.path.join(s1, "keep.txt"), SENTINELS["keep.txt"])
    rt("sweep into a folder whose cases/ is a regular file", ["sweep", "--spec", specp,
                                                             "--out", s1, "--quiet"],
       protect=[os.path.join(s1, "cases"), os.path.join(s1, "keep.txt")])
    s2 = os.path.join(R, "sw-results-dir")
    rmtree(s2)
    mkdirs(os.path.join(s2, "results.csv", "inner"))
    rt("sweep whose results.csv is a non-empty directory", ["sweep", "--spec", specp,
                                                           "--out", s2, "--quiet"],
       protect=[os.path.join(s2, "results.csv")])
    s3 = os.path.join(R, "sw-failing")
    rmtree(s3)
    fspec = write(os.path.join(R, "sweep-scc.toml"),
                  'experiment = "scc"\nconfig = "../configs/scc-small.toml"\n'
                  'metrics = ["corrected_contrast"]\n\n[base.cache]\ndir = "%s"\n\n'
                  '[[parameter]]\nkey = "aberrations.seed"\nvalues = [3, 4]\n' % afile)
    rt("sweep whose every case fails at run time (scc, cache.dir a regular file)",
       ["sweep", "--spec", fspec, "--out", s3, "--quiet"], protect=[afile],
       extra_check=lambda rc, so, err: ["a temporary case folder was left: %s" % temporaries(s3)]
       if temporaries(s3) else [],
       repro=["mkdir -p $T/rt && printf 'just a file\\n' > $T/rt/a-file",
              "cat > $T/rt/sweep-scc.toml <<'EOF'\n%sEOF" % rel(read(fspec).decode())])
    s4a, s4b = os.path.join(R, "sw-shard-a"), os.path.join(R, "sw-shard-b")
    for d in (s4a, s4b):
        rmtree(d)
    other = write(os.path.join(R, "sweep-other.toml"), SMALL_SWEEP.replace(
        "image_size = 96", "image_size = 144") + SWEEP_PARAMS)
    for sp, d, k in ((specp, s4a, "1/2"), (other, s4b, "2/2")):
        r = run([BIN, "sweep", "--spec", sp, "--out", d, "--quiet", "--shard", k])
        assert r[0] == 0, r[2]
    rt("sweep merge of two different sweeps' shards", ["sweep", "merge", s4a, s4b,
                                                      "--quiet"], expected_rc=(1, 2),
       protect=[s4a, s4b])
    s5 = os.path.join(R, "sw-shard-c")
    rmtree(s5)
    run([BIN, "sweep", "--spec", specp, "--out", s5, "--quiet", "--shard", "1/2"])
    rt("sweep merge of one shard of two (cases missing)", ["sweep", "merge", s5, "--quiet"],
       expected_rc=(1, 2), protect=[s5])
    rt("sweep merge of a folder that does not exist", ["sweep", "merge",
                                                      os.path.join(R, "no-such-sweep"),
                                                      "--quiet"], expected_rc=(1, 2))


# ----------------------------------------------------------------------------------------------
# class 3: corruptions


def flip(path, offset):
    b = bytearray(read(path))
    b[offset % len(b)] ^= 0xFF
    write(path, bytes(b))


def header_len(data):
    return data.index(b"\n\n") + 2


def battery_corruption():
    Q = small("scc")
    C = mkdirs(os.path.join(T, "cc"))
    ref = os.path.join(C, "ref")
    rmtree(ref)
    rc, so, err, dt = run([BIN, "scc"] + Q + ["--out", ref, "--quiet"])
    assert rc == 0, err
    # Control: the same run again into its own folder reuses the caches, same bytes.
    ctl = os.path.join(C, "control")
    shutil.copytree(ref, ctl, symlinks=True)
    rc, so, err, dt = run([BIN, "scc"] + Q + ["--out", ctl, "--quiet"])
    cache_status = json.load(open(os.path.join(ctl, "summary.json"))).get("cache")
    d = diff_snap(snapshot(ref, True), snapshot(ctl, True))
    record("corruption", render([BIN, "scc"] + Q + ["--out", ctl, "--quiet"]),
           "control: rerun into a copy of a clean run's folder (valid caches)",
           "exit 0, cache 'reused', masked bytes equal", rc, err,
           rc == 0 and not d and cache_status == "reused",
           ("cache: %s; " % cache_status) + (d or "masked bytes equal"))
    rmtree(ctl)
    refsnap = snapshot(ref, True)
    cache = os.path.join(ref, "cache")
    names = sorted(os.listdir(cache))
    cal = next(n for n in names if n.startswith("scc-calibration-"))
    apod = next(n for n in names if n.startswith("aplc-apodizer-"))
    aber = next(n for n in names if n.startswith("scc-aberrations-"))
    # A valid calibration of another configuration (seed 4), for the foreign-file case.
    foreign = os.path.join(C, "foreign")
    rmtree(foreign)
    run([BIN, "scc"] + Q + ["--set", "aberrations.seed=4", "--out", foreign, "--quiet"])
    fcal = next(n for n in os.listdir(os.path.join(foreign, "cache"))
                if n.startswith("scc-calibration-"))
    fapod = next(n for n in os.listdir(os.path.join(foreign, "cache"))
                 if n.startswith("aplc-apodizer-"))
    fother = os.path.join(C, "foreign-apod")
    rmtree(fother)
    run([BIN, "scc"] + Q + ["--set", "coronagraph.apodizer.candidates=5", "--out", fother,
                            "--quiet"])
    fapod2 = next(n for n in os.listdir(os.path.join(fother, "cache"))
                  if n.startswith("aplc-apodizer-"))

    def case(what, target, corrupt, repro, preexec=None, note_root=False):
        work = os.path.join(C, "work")
        rmtree(work)
        shutil.copytree(ref, work, symlinks=True)
        p = os.path.join(work, "cache", target)
        corrupt(p)
        args = [BIN, "scc"] + Q + ["--out", work, "--quiet"]
        old = {k: v for k, v in snapshot(work).items() if not k.startswith("cache")}
        rc, so, err, dt = run(args, timeout=60, preexec=preexec)
        why = []
        status = None
        if rc == 0:
            try:
                status = json.load(open(os.path.join(work, "summary.json"))).get("cache")
            except (OSError, ValueError) as e:
                why.append("summary.json unreadable: %s" % e)
            snap = snapshot(work, True)
            # the cache folder may be healed (rewritten) or not; compare the run's outputs
            outs = {k: v for k, v in snap.items() if not k.startswith("cache")}
            refouts = {k: v for k, v in refsnap.items() if not k.startswith("cache")}
            d = diff_snap(refouts, outs)
            if d:
                why.append("outputs differ from a clean run's (%s)" % d)
            if target == cal and status == "reused" and not note_root:
                why.append("the corrupted calibration was reported reused")
            if "panicked" in err:
                why.append("panic text on stderr")
        else:
            why = one_line_checks(rc, err, {1})
            d = diff_snap(old, {k: v for k, v in snapshot(work).items()
                                if not k.startswith("cache")})
            if d:
                why.append("old files of the folder changed (%s)" % d)
        tmps = temporaries(work)
        if tmps:
            why.append("temporaries left: %s" % ", ".join(tmps))
        healed = describe(p, False) == describe(os.path.join(ref, "cache", target), False)
        notes = "cache: %s; cache file afterwards %s" % (
            status, "restored to the clean bytes" if healed else "not restored")
        if note_root:
            notes += ("; running as root, chmod 000 does not bite: the file is read and, "
                      "being valid, reused (the right outcome)")
        if why:
            notes = "; ".join(why) + "; " + notes
        record("corruption", render(args), "%s (%s)" % (what, target.split("-")[0] + "-" +
                                                         target.split("-")[1]),
               "exit 0 with a clean run's bytes (recomputed) or exit 1 one line", rc, err,
               not why, notes,
               [CLEAN_REF, repro.replace("{f}", "$T/cc/work/cache/" + target)])

    global CLEAN_REF
    CLEAN_REF = ("%s && rm -rf $T/cc/work && cp -a $T/cc/ref $T/cc/work"
                 % render([BIN, "scc"] + Q + ["--out", ref, "--quiet"]))

    def trunc(n):
        return lambda p: os.truncate(p, n(os.path.getsize(p)))

    def py(snippet):
        return "python3 -c %s {f}" % shq(snippet)

    for tgt in (cal, apod, aber):
        case("truncated to half", tgt, trunc(lambda s: s // 2), "truncate -s 50% {f}")
        case("zero length", tgt, trunc(lambda s: 0), "truncate -s 0 {f}")
        case("a byte flipped in the middle of the payload", tgt,
             lambda p: flip(p, (header_len(read(p)) + os.path.getsize(p)) // 2),
             py("import sys;p=sys.argv[1];b=bytearray(open(p,'rb').read());"
                "h=b.index(b'\\n\\n')+2;i=(h+len(b))//2;b[i]^=255;open(p,'wb').write(b)"))
        case("wrong magic line", tgt, lambda p: write(p, b"XNWFC" + read(p)[5:]),
             "printf XNWFC | dd of={f} conv=notrunc")
        case("replaced by a directory", tgt, lambda p: (os.remove(p), mkdirs(p)),
             "rm {f} && mkdir {f}")
    case("truncated by one byte", cal, trunc(lambda s: s - 1), "truncate -s -1 {f}")
    case("one byte appended", cal, lambda p: write(p, read(p) + b"\0"),
         "printf '\\0' >> {f}")
    case("the header only (payload cut off)", cal,
         lambda p: write(p, read(p)[:header_len(read(p))]),
         py("import sys;p=sys.argv[1];b=open(p,'rb').read();"
            "open(p,'wb').write(b[:b.index(b'\\n\\n')+2])"))
    case("the last byte flipped", cal, lambda p: flip(p, -1),
         py("import sys;p=sys.argv[1];b=bytearray(open(p,'rb').read());b[-1]^=255;"
            "open(p,'wb').write(b)"))
    case("a digit of the 'modes' header line changed", cal,
         lambda p: write(p, read(p).replace(b"\nmodes 176\n", b"\nmodes 177\n", 1)),
         "sed -i 's/^modes 176$/modes 177/' {f}")
    case("a byte of the key line flipped", apod,
         lambda p: write(p, bytes(_flip_in_key(read(p)))),
         py("import sys;p=sys.argv[1];b=bytearray(open(p,'rb').read());"
            "i=b.index(b'\\nkey ')+6;b[i]^=1;open(p,'wb').write(b)"))
    case("payload_bytes header set to 10^15", cal,
         lambda p: write(p, re.sub(rb"\npayload_bytes \d+\n", b"\npayload_bytes "
                                   b"1000000000000000\n", read(p), count=1)),
         "sed -i 's/^payload_bytes [0-9]*$/payload_bytes 1000000000000000/' {f}",
         preexec=limit_address_space(8 << 30))
    case("the version line changed (another calibration format)", cal,
         lambda p: write(p, re.sub(rb"\nversion [^\n]*\n", b"\nversion calibration-format 0\n",
                                   read(p), count=1)),
         "sed -i 's/^version .*/version calibration-format 0/' {f}")
    case("random bytes of the same length", cal,
         lambda p: write(p, hashlib.shake_256(b"battery").digest(os.path.getsize(p))),
         "head -c $(stat -c %s {f}) /dev/urandom > {f}.new && mv {f}.new {f}")
    case("a valid calibration of another configuration (seed 4) under this name", cal,
         lambda p: shutil.copyfile(os.path.join(foreign, "cache", fcal), p),
         "cp <the cache of the same run with --set aberrations.seed=4>/%s {f}" % fcal)
    case("a valid apodizer of another configuration (candidates 5) under this name", apod,
         lambda p: shutil.copyfile(os.path.join(fother, "cache", fapod2), p),
         "cp <the cache of the same run with --set coronagraph.apodizer.candidates=5>/%s {f}"
         % fapod2)
    case("a symlink to /dev/null", cal, lambda p: (os.remove(p), os.symlink("/dev/null", p)),
         "ln -sf /dev/null {f}")
    case("a symlink to /dev/zero (endless zeros; RLIMIT_AS 8 GiB as a guard)", cal,
         lambda p: (os.remove(p), os.symlink("/dev/zero", p)), "ln -sf /dev/zero {f}",
         preexec=limit_address_space(8 << 30))
    case("a dangling symlink", cal,
         lambda p: (os.remove(p), os.symlink(os.path.join(T, "nowhere.bin"), p)),
         "ln -sf $T/nowhere.bin {f}")
    case("chmod 000", cal, lambda p: os.chmod(p, 0), "chmod 000 {f}", note_root=IS_ROOT)
    work = os.path.join(C, "work")
    rmtree(work)
    shutil.copytree(ref, work, symlinks=True)
    rmtree(os.path.join(work, "cache"))
    write(os.path.join(work, "cache"), "not a folder\n")
    args = [BIN, "scc"] + Q + ["--out", work, "--quiet"]
    before = snapshot(work)
    rc, so, err, dt = run(args)
    why = one_line_checks(rc, err, {1}) if rc != 0 else []
    if rc == 0:
        d = diff_snap({k: v for k, v in refsnap.items() if not k.startswith("cache")},
                      {k: v for k, v in snapshot(work, True).items() if not k.startswith("cache")})
        if d:
            why.append("outputs differ (%s)" % d)
    else:
        d = diff_snap(before, snapshot(work))
        if d:
            why.append("old files changed (%s)" % d)
    record("corruption", render(args), "the cache folder itself replaced by a regular file",
           "exit 1 one line, old files intact (or exit 0 with a clean run's bytes)", rc, err,
           not why, "; ".join(why),
           [CLEAN_REF + " && rm -r $T/cc/work/cache && "
            "echo x > $T/cc/work/cache"])
    # A stale temporary of the cache's own writer (the shape `.<name>.<pid>.tmp`).
    work = os.path.join(C, "work")
    rmtree(work)
    shutil.copytree(ref, work, symlinks=True)
    os.remove(os.path.join(work, "cache", cal))
    stale = os.path.join(work, "cache", ".%s.999999.tmp" % cal)
    write(stale, b"half a calibration")
    rc, so, err, dt = run(args)
    why = [] if rc == 0 else one_line_checks(rc, err, {1})
    d = diff_snap({k: v for k, v in refsnap.items() if not k.startswith("cache")},
                  {k: v for k, v in snapshot(work, True).items() if not k.startswith("cache")})
    if d:
        why.append("outputs differ (%s)" % d)
    if os.path.exists(stale):
        why.append("the dead process's cache temporary stays: cache/%s"
                   % os.path.basename(stale))
    record("corruption", render(args),
           "a dead process's half-written cache temporary (.<name>.<pid>.tmp) beside a "
           "missing calibration", "exit 0, clean bytes, the stale temporary removed", rc, err,
           not why, "; ".join(why),
           [CLEAN_REF + " && rm $T/cc/work/cache/%s && "
            "printf 'half a calibration' > $T/cc/work/cache/.%s.999999.tmp" % (cal, cal)])
    # A sweep's finished case folders (no checksum on them: beyond the stated cache contract).
    specp = write(os.path.join(C, "sweep.toml"), SMALL_SWEEP + SWEEP_PARAMS)
    sref = os.path.join(C, "sw-ref")
    rmtree(sref)
    rc, so, err, dt = run([BIN, "sweep", "--spec", specp, "--out", sref, "--quiet"])
    assert rc == 0, err
    srefsnap = snapshot(sref, True)
    hashes = sorted(os.listdir(os.path.join(sref, "cases")))

    def swcase(what, corrupt, repro):
        work = os.path.join(C, "sw-work")
        rmtree(work)
        shutil.copytree(sref, work, symlinks=True)
        corrupt(os.path.join(work, "cases", hashes[0]))
        args = [BIN, "sweep", "--spec", specp, "--out", work, "--quiet"]
        rc, so, err, dt = run(args)
        why = []
        if rc == 0:
            d = diff_snap(srefsnap, snapshot(work, True))
            if d:
                why.append("the sweep's folder differs from a clean sweep's (%s)" % d)
        else:
            why = one_line_checks(rc, err, {1})
        record("corruption", render(args), "sweep resume: " + what,
               "exit 0 with a clean sweep's bytes (case rerun) or exit 1 one line", rc, err,
               not why, "; ".join(why),
               ["mkdir -p $T/cc && cp $T/configs/sweeps/psf-small.toml $T/cc/sweep.toml && "
                "%s sweep --spec $T/cc/sweep.toml --out $T/cc/sw-work --quiet" % BIN,
                repro.replace("{c}", "$T/cc/sw-work/cases/" + hashes[0])])
    swcase("a finished case's summary.json truncated to half",
           lambda c: os.truncate(os.path.join(c, "summary.json"),
                                 os.path.getsize(os.path.join(c, "summary.json")) // 2),
           "truncate -s 50% {c}/summary.json")
    swcase("a finished case's summary.json replaced by a directory",
           lambda c: (os.remove(os.path.join(c, "summary.json")),
                      mkdirs(os.path.join(c, "summary.json"))),
           "rm {c}/summary.json && mkdir {c}/summary.json")
    swcase("a digit of a finished case's summary.json changed (still valid JSON; case "
           "folders carry no checksum, so this is beyond the stated cache contract)",
           lambda c: write(os.path.join(c, "summary.json"),
                           re.sub(rb'("peak": )(\d)', lambda m: m.group(1) + (
                               b"9" if m.group(2) != b"9" else b"8"),
                                  read(os.path.join(c, "summary.json")), count=1)),
           "sed -i -E 's/(\"peak\": )[0-9]/\\19/' {c}/summary.json")


def _flip_in_key(b):
    b = bytearray(b)
    i = b.index(b"\nkey ") + 6
    b[i] ^= 1
    return b


# ----------------------------------------------------------------------------------------------
# class 4: kills


def battery_kill():
    K = mkdirs(os.path.join(T, "kill"))
    specp = write(os.path.join(K, "sweep.toml"), SMALL_SWEEP.replace(
        "image_size = 96", "image_size = 768") + SWEEP_PARAMS)
    runs = {
        "psf 2048 px (psf-clear, 130 MB of output)": ["psf", "--config", cfg("psf-clear.toml"),
                                                      "--quiet"],
        "null 2048 px (airy-ring, supersampling 2)": ["null", "--config", cfg("airy-ring.toml"),
                                                      "--set", "supersampling=2", "--quiet"],
        "coronagraph 128 / 512 px": ["coronagraph", "--config", cfg("gpi-aplc.toml"),
                                     "--set", "pupil_pixels=128", "--set", "image_size=512",
                                     "--set", "supersampling=2", "--quiet"],
        "lab 128 px": ["lab", "--config", cfg("lab.toml"), "--quiet"],
        "scc small (with its cache)": ["scc", "--config", cfg("scc-small.toml"), "--quiet"],
        "sweep of 8 psf cases at 768 px": ["sweep", "--spec", specp, "--quiet"],
    }
    refs = {}
    for name, args in runs.items():
        out = os.path.join(K, "ref-%d" % len(refs))
        rmtree(out)
        rc, so, err, dt = run([BIN] + args + ["--out", out])
        assert rc == 0, (name, err)
        refs[name] = (out, snapshot(out, True), dt)
        print("  reference %-45s %.2f s" % (name, dt), flush=True)

    def attempt(full, out, sig, when, dt):
        """One killed run: (killed while running, seconds, exit, temporary seen, left)."""
        rmtree(out)
        t0 = time.monotonic()
        p = subprocess.Popen(full, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=T)
        seen = None
        if isinstance(when, float):
            deadline = t0 + when * dt
            while time.monotonic() < deadline and p.poll() is None:
                time.sleep(0.001)
        else:  # (pattern, delay): the moment a temporary name matching it appears
            pattern, delay = when
            while p.poll() is None and time.monotonic() - t0 < 30:
                t = [x for x in temporaries(out) if re.search(pattern, x)]
                if t:
                    seen = t[0]
                    break
                time.sleep(0.0003)
            if delay:
                time.sleep(delay)
        alive = p.poll() is None
        at = time.monotonic() - t0
        if alive:
            p.send_signal(sig)
        krc = p.wait()
        valid = alive and (isinstance(when, float) or seen is not None)
        return valid, at, krc, seen, temporaries(out)

    def kill_case(name, sig, when, desc):
        """Kills a run (up to 4 tries, until one is signalled while running and, for a
        trigger on a temporary, after it was seen), then reruns the same command."""
        args = runs[name]
        out = os.path.join(K, "work")
        ref, refsnap, dt = refs[name]
        full = [BIN] + args + ["--out", out]
        w = when
        for tries in range(1, 5):
            valid, at, krc, seen, left = attempt(full, out, sig, w, dt)
            if valid:
                break
            if isinstance(w, float):
                w = w * 0.6
        rc, so, err, dt2 = run(full)
        why = []
        if rc != 0:
            why.append("the rerun's exit code is %s" % rc)
        if err.strip():
            why.append("the rerun printed on stderr")
        tmps = temporaries(out)
        if tmps:
            why.append("temporaries left after the rerun: %s" % ", ".join(tmps))
        d = diff_snap(refsnap, snapshot(out, True))
        if d:
            why.append("bytes differ from an uninterrupted run (%s)" % d)
        notes = "killed at %.3f s of a %.2f s reference run (%s; try %d)%s; the killed run's "\
                "exit %s; temporaries after the kill: %s" % (
                    at, dt, desc, tries, "" if valid else
                    " -- INCONCLUSIVE: the run had finished (or the temporary was never seen) "
                    "before the signal in 4 tries", krc, ", ".join(left) if left else "none")
        if seen:
            notes += "; first matching temporary seen: " + seen
        if why:
            notes = "; ".join(why) + "; " + notes
        ok = not why
        record("kill", render(full), "%s: %s %s" % (name, signal.Signals(sig).name, desc),
               "rerun exit 0, no temporaries, masked bytes equal", rc, err,
               ok if valid or not ok else None, notes,
               ["%s &  sleep %.3f; kill -%s $!   # then rerun the same command" %
                (render(full), at, signal.Signals(sig).name[3:])])
        rmtree(out)

    KILL, TERM = signal.SIGKILL, signal.SIGTERM
    psf = "psf 2048 px (psf-clear, 130 MB of output)"
    kill_case(psf, KILL, 0.3, "at 30% of the run")
    kill_case(psf, KILL, (r"\.tmp$", 0), "the moment a temporary appears")
    kill_case(psf, KILL, (r"\.tmp$", 0.02), "20 ms after a temporary appears")
    kill_case(psf, TERM, (r"\.tmp$", 0.005), "5 ms after a temporary appears")
    nul = "null 2048 px (airy-ring, supersampling 2)"
    kill_case(nul, KILL, (r"\.tmp$", 0.002), "2 ms after a temporary appears")
    kill_case(nul, TERM, 0.5, "at 50% of the run")
    cor = "coronagraph 128 / 512 px"
    kill_case(cor, KILL, 0.5, "at 50% of the run")
    kill_case(cor, KILL, (r"\.tmp$", 0), "the moment a temporary appears")
    lab = "lab 128 px"
    kill_case(lab, KILL, 0.6, "at 60% of the run")
    kill_case(lab, KILL, (r"\.tmp$", 0), "the moment a temporary appears")
    scc = "scc small (with its cache)"
    kill_case(scc, KILL, (r"^cache/\..*calibration.*\.tmp$", 0),
              "the moment the calibration cache's temporary appears")
    kill_case(scc, KILL, (r"^cache/\.aplc-apodizer.*\.tmp$", 0),
              "the moment the apodizer cache's temporary appears")
    kill_case(scc, KILL, (r"^cache/\.scc-aberrations.*\.tmp$", 0),
              "the moment the aberration cache's temporary appears")
    kill_case(scc, TERM, 0.5, "at 50% of the run")
    kill_case(scc, KILL, (r"^\.[^/]*\.tmp$", 0), "the moment an output temporary appears")
    sw = "sweep of 8 psf cases at 768 px"
    kill_case(sw, KILL, 0.3, "at 30% of the sweep")
    kill_case(sw, KILL, 0.7, "at 70% of the sweep")
    kill_case(sw, TERM, 0.5, "at 50% of the sweep")
    kill_case(sw, KILL, (r"^cases/\.[^/]*\.tmp/\..*\.tmp$", 0),
              "the moment a file temporary appears inside a case's temporary folder")
    kill_case(sw, KILL, (r"^\.results.*\.tmp$|^plots/\..*\.tmp$", 0),
              "the moment the table's temporaries appear")


# ----------------------------------------------------------------------------------------------
# the report


def md(s):
    return str(s).replace("|", "\\|").replace("\n", "\\n")


def write_report(path, started, secs):
    classes = ["bad-input", "runtime", "corruption", "kill"]
    tally = {c: (sum(1 for x in CASES if x["cls"] == c and x["ok"] is not None),
                 sum(1 for x in CASES if x["cls"] == c and x["ok"])) for c in classes}
    inconclusive = {c: sum(1 for x in CASES if x["cls"] == c and x["ok"] is None)
                    for c in classes}
    L = []
    L.append("# snwfc adversarial battery: report\n")
    L.append("Generated by `scripts/adversarial/battery.py` (Python standard library only) on "
             "%s in %.0f s, binary `%s` (%s), running as %s. Every command ran under a fresh "
             "temporary directory, written `$T` below; the shipped configs were copied to "
             "`$T/configs/`.\n" % (started, secs, BIN, run([BIN, "--version"])[1].strip(),
                                   "root (chmod-based cases cannot bite)" if IS_ROOT
                                   else "uid %d" % os.geteuid()))
    L.append("## Tally\n")
    L.append("| class | tried | as required | not as required |")
    L.append("|---|---|---|---|")
    for c in classes:
        L.append("| %s | %d | %d | %d |" % (c, tally[c][0], tally[c][1],
                                            tally[c][0] - tally[c][1]))
    L.append("")
    for c in classes:
        L.append("- %s: %d tried, %d as required%s" % (
            c, tally[c][0], tally[c][1], " (%d more inconclusive: the signal came after the "
            "run had ended, not counted)" % inconclusive[c] if inconclusive[c] else ""))
    L.append("")
    bad = [x for x in CASES if x["ok"] is False]
    L.append("## Findings (%d)\n" % len(bad))
    if not bad:
        L.append("None: every case behaved as required.\n")
    for i, x in enumerate(bad, 1):
        L.append("### F%d. [%s] %s\n" % (i, x["cls"], x["what"]))
        L.append("- expected: %s" % x["expected"])
        L.append("- observed: exit %s, stderr: `%s`" % (x["rc"], x["err"] or "(empty)"))
        L.append("- why it fails the contract: %s" % x["notes"])
        L.append("- reproduce (`T=$(mktemp -d); cp -r configs $T/`):\n")
        L.append("```sh")
        for r in x["repro"]:
            L.append(r)
        L.append(x["cmd"])
        L.append("```\n")
    L.append("## Scope and caveats\n")
    L.append("- Running as root, file and folder modes (chmod 000 / 555) do not bite: those "
             "cases are recorded with what root gets (a normal run) and say so; unwritable "
             "places are instead a regular file or /dev/null in the way, /proc and the "
             "read-only /sys, dangling and looping symlinks, a 300-character name, and a "
             "full disk simulated with RLIMIT_FSIZE (SIGXFSZ ignored, so writes fail with "
             "EFBIG).")
    L.append("- Kills are races: each kill case retries (up to 4 times) until the signal "
             "lands while the run is alive (and, for a trigger on a temporary, after the "
             "temporary was seen); a case that never manages it is marked inconclusive and "
             "left out of the tally. The notes of each kill give the moment, the killed "
             "run's exit status and the temporaries it left.")
    L.append("- Byte comparisons mask only the FITS `DATE` and `CHECKSUM` cards (CHECKSUM "
             "covers the header, so it follows DATE; `DATASUM` is compared) and, in "
             "summary.json, the wall-time keys (`_s`, `_seconds`) and the SCC `cache` status "
             "line. The control case of the corruption class checks that this masking makes "
             "two clean runs equal.")
    L.append("- The sweep-resume digit case goes beyond the stated contract (finished case "
             "folders carry no checksum); it is listed because a resumed sweep then "
             "publishes the altered number without a word.\n")
    L.append("## Every case\n")
    L.append("Checks: bad input = exit 2, exactly one stderr line naming the parameter, no "
             "`panicked`, no folder created (odd cases) or an existing folder of old files "
             "(`keep.txt`, `summary.json`, `old.fits`) byte-identical (even cases, marked "
             "[existing folder]). Run time = the expected exit code, one line, the protected "
             "paths byte-identical. Corruption = exit 0 and every output (outside `cache/`) "
             "equal to a clean run's after masking (FITS `DATE` and `CHECKSUM` cards; summary.json keys ending "
             "in `_s`/`_seconds` and the `cache` status), and a corrupted calibration not "
             "reported `reused`; or exit 1 with one line. Kill = the same command again exits "
             "0, no names with `.tmp` anywhere under the folder, masked bytes equal to an "
             "uninterrupted run's.\n")
    L.append("| # | class | command | what was done | expected | exit | stderr (first line) "
             "| result | notes |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for i, x in enumerate(CASES, 1):
        L.append("| %d | %s | `%s` | %s | %s | %s | %s | %s | %s |" % (
            i, x["cls"], md(x["cmd"]), md(x["what"]), md(x["expected"]), x["rc"],
            md(x["err"]), "pass" if x["ok"] else ("inconclusive" if x["ok"] is None else "**FAIL**"), md(x["notes"])))
    L.append("")
    with open(path, "w") as f:
        f.write("\n".join(L))
    return tally


def main():
    global BIN, T
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=os.environ.get("SNWFC", BIN))
    ap.add_argument("--report", default=os.path.join(HERE, "report.md"))
    ap.add_argument("--only", default="bad-input,runtime,corruption,kill")
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    a = ap.parse_args()
    BIN = os.path.abspath(a.bin)
    T = tempfile.mkdtemp(prefix="snwfc-battery-")
    shutil.copytree(CONFIGS, os.path.join(T, "configs"))
    started = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    t0 = time.monotonic()
    only = set(a.only.split(","))
    try:
        if "bad-input" in only:
            battery_bad_input()
        if "runtime" in only:
            battery_runtime()
        if "corruption" in only:
            battery_corruption()
        if "kill" in only:
            battery_kill()
    finally:
        secs = time.monotonic() - t0
        tally = write_report(a.report, started, secs)
        if a.keep:
            print("kept", T)
        else:
            rmtree(T)
    print()
    for c, (n, m) in tally.items():
        print("%-10s %d tried, %d as required" % (c, n, m))
    print("findings: %d; report: %s (%.0f s)" % (sum(n - m for n, m in tally.values()),
                                                 a.report, secs))


if __name__ == "__main__":
    main()
