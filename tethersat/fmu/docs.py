"""documentation/index.html of each FMU, generated from the variable tables."""

from __future__ import annotations

import html

from .. import __version__
from ..errors import interval_text
from ..errors import number_text as human
from .tables import DEFAULT_EXPERIMENTS, SPECS, UNITS

OVERVIEW = {
    "TetherSat": """
<p>A subsatellite of mass <i>m</i> hangs below an orbiter on a massless elastic tether of
unstretched length <i>l<sub>u</sub></i> and stiffness <i>EA</i>. The equations are those of
G. de Matteis and L. M. de Socio, <i>Dynamics of a Tethered Satellite in Elliptical,
Non-Equatorial Orbits</i>: Hill's equations in a frame rotating on the reference circle of radius
R0 (x toward the Earth's centre, y opposite to the orbital velocity, z along the orbit normal),
the tether force <i>EA</i> max(l/l<sub>u</sub> - 1, 0) toward the orbiter (a slack tether does not
push), and aerodynamic drag <i>&rho; C<sub>D</sub>S V<sup>2</sup>/2</i> on the subsatellite in an
atmosphere rotating with the Earth (Eqs. 17-23). The orbiter moves on its relative ellipse to
first order in the eccentricity, x<sub>B</sub> = e R0 cos &omega;t, y<sub>B</sub> = -2 e R0
sin &omega;t (Eq. 4). The density is taken at the subsatellite's altitude above the WGS-84
ellipsoid at the geocentric latitude sin &phi; = sin i sin &omega;t (Eq. 24).</p>
<p>Time is in seconds, t = 0 at perigee and at the ascending node;
&omega; = sqrt(&mu;/R0<sup>3</sup>).
The FMU starts at the stationary equilibrium (solved with the embedded US76 atmosphere), offset
laterally by <code>dy0</code>, on the orbiter's relative ellipse when e &gt; 0. It integrates
with fixed-step RK4: each communication step is cut into equal steps no longer than
<code>internal_step</code>. The 3-D model with both e &gt; 0 and i &gt; 0 is an extension of the
paper, which treats them separately.</p>
<h3>External atmosphere</h3>
<p>With <code>external_atmosphere = true</code> the inputs <code>rho</code> and
<code>drho_dh</code> (for example from the Atmosphere FMU fed by this FMU's
<code>altitude</code>) are held from the communication point at altitude h<sub>k</sub> and
extrapolated linearly inside the step: &rho;(h) = rho + drho_dh (h - h<sub>k</sub>). A step
whose extrapolated density turns negative is refused (fmi2Discard).</p>
""",
    "Orbit": """
<p>The reference circular orbit of radius R0, rate &omega; = sqrt(&mu;/R0<sup>3</sup>), and the
orbiter's offset from it to first order in the eccentricity (Eq. 4 of de Matteis &amp; de Socio):
x<sub>B</sub> = e R0 cos &omega;t (toward the Earth), y<sub>B</sub> = -2 e R0 sin &omega;t
(opposite to the velocity). t = 0 at perigee and at the ascending node. Outputs e and i are
meant to feed the TetherSat FMU's inputs of the same names.</p>
""",
    "Reel": """
<p>A reel controller for the TetherSat FMU: Rupp's tension control law (C. C. Rupp, <i>A
tether tension control law for tethered subsatellites deployed along local vertical</i>, NASA
TM X-64963, 1975) with a reel servo. The commanded length l<sub>c</sub> ramps exponentially,
l<sub>c</sub>' = c l<sub>c</sub> (<code>phase_rate</code>: c &gt; 0 deploys, c &lt; 0
retrieves), from TetherSat's length to <code>target_length</code>, then holds it. The tension
asked for is T<sub>c</sub> = m &omega;<sup>2</sup> [3 l<sub>c</sub> + k<sub>l</sub> (l -
l<sub>c</sub>) + k<sub>v</sub> l'/&omega;] (not below zero), l the stretched length
l<sub>u</sub> (1 + T/EA); the output <code>reel_rate</code> drives the unstretched length toward
l / (1 + T<sub>c</sub>/EA) with the time constant <code>servo_time</code>, on top of the
ramp's rate. About the local vertical the length mode obeys dl'' + k<sub>v</sub> &omega; dl' +
(k<sub>l</sub> - 3) &omega;<sup>2</sup> dl = 0: stable for k<sub>l</sub> &gt; 3, k<sub>v</sub>
&gt; 0. The ramp pauses while |pitch| &gt; <code>pitch_limit</code>. With
<code>control = false</code> the reel runs the ramp open loop. Connect TetherSat's tension,
unstretched_length, length_rate and pitch to the inputs of the same names, and
<code>reel_rate</code> to TetherSat's; step TetherSat first.</p>
""",
    "Atmosphere": """
<p>Density &rho;(h) and its gradient d&rho;/dh at a geometric altitude h. Model 1 is the U.S.
Standard Atmosphere 1976, 80-1000 km: ln &rho; is a C2 cubic spline on a 1-km table that passes
through the standard's published values, so the log-gradient d ln &rho;/dh that drives the
tether's aerodynamic instability is continuous. Model 2 is &rho;0 exp(-(h - h0)/H), valid
80-1000 km. Outputs follow the altitude input at once (direct feedthrough). An altitude outside
80-1000 km is refused by fmi2SetReal (fmi2Error, the reason in the log).</p>
""",
}

# What a host may and may not do, and what it gets: (the call, the status, what happens).
# docs/fmus.md shows the same rows, written from here when the site is built.
HOST_RULES = (
    (
        "fmi2Instantiate with another GUID, fmuType ModelExchange, or a resource location without "
        "this FMU's resources",
        "NULL",
        "the reason is logged; nothing is created",
    ),
    (
        "any call on a freed or foreign instance pointer",
        "fmi2Error",
        "nothing is dereferenced (fmi2FreeInstance twice is ignored)",
    ),
    (
        "a call the FMI 2.0 state machine forbids (fmi2DoStep before fmi2ExitInitializationMode "
        "or after fmi2Terminate, a second fmi2EnterInitializationMode, fmi2Get* before "
        "fmi2EnterInitializationMode)",
        "fmi2Error",
        "logged; the instance is unchanged",
    ),
    (
        "an unknown value reference, or one of another type",
        "fmi2Error",
        "logged with the value reference; nothing is set",
    ),
    (
        "fmi2Set* on an output, or on a fixed parameter after fmi2ExitInitializationMode",
        "fmi2Error",
        "logged with the variable's name; nothing is set (fmi2Reset to change it)",
    ),
    (
        "a value outside the variable's min/max, NaN or infinite; a Boolean other than 0 or 1",
        "fmi2Error",
        "logged with the name, the value and the range; nothing is set",
    ),
    (
        "parameters that are in range one by one but not together (a tether too long for the "
        "orbit, a tether too soft)",
        "fmi2Error from fmi2ExitInitializationMode",
        "logged; still in initialization mode: correct them and exit again, or fmi2Reset",
    ),
    (
        "fmi2DoStep with currentCommunicationPoint other than the FMU's time, a step that is "
        "not finite and > 0, or one too small to change the time at its magnitude",
        "fmi2Error",
        "logged; the state stays",
    ),
    (
        "fmi2DoStep that needs more than 1,000,000 internal steps (communication step over "
        "internal_step)",
        "fmi2Error",
        "logged with the largest step allowed; the state stays",
    ),
    (
        "fmi2DoStep that takes the subsatellite out of 80-1000 km (the physics ends the run)",
        "fmi2Discard, and fmi2GetBooleanStatus(fmi2Terminated) true",
        "logged; the state stays at the start of the step (fmi2LastSuccessfulTime); a retry gets "
        "the same Discard at once; fmi2SetFMUstate to an earlier state or fmi2Reset goes on",
    ),
    (
        "fmi2DoStep with a density extrapolated below zero over the step",
        "fmi2Discard, fmi2Terminated false",
        "logged; the state stays: a shorter step may succeed",
    ),
    (
        "fmi2SetFMUstate or fmi2FreeFMUstate with a state that is not this FMU's",
        "fmi2Error",
        "logged; nothing is restored or freed",
    ),
    (
        "fmi2DeSerializeFMUstate with bytes that are not a state of this FMU (format tag, GUID, "
        "length or CRC-32 wrong)",
        "fmi2Error",
        "logged; no state is made",
    ),
    (
        "fmi2GetDirectionalDerivative, fmi2SetRealInputDerivatives, "
        "fmi2GetRealOutputDerivatives, fmi2CancelStep",
        "fmi2Error",
        "logged: not provided",
    ),
)


def host_rules_html() -> str:
    """The rules a host must follow with our FMUs, as HTML."""
    rows = "".join(
        f"<tr><td>{html.escape(a)}</td><td>{html.escape(b)}</td><td>{html.escape(c)}</td></tr>\n"
        for a, b, c in HOST_RULES
    )
    return f"<table><tr><th>the host does</th><th>it gets</th><th>and</th></tr>\n{rows}</table>"


def host_rules_markdown() -> str:
    """The rules a host must follow with our FMUs, as markdown (docs/fmus.md)."""
    rows = "".join(f"| {a} | {b} | {c} |\n" for a, b, c in HOST_RULES)
    return "| the host does | it gets | and |\n|---|---|---|\n" + rows


ERRORS = """
<h3>Calls, statuses and messages</h3>
<p>The FMU's binary is a C front before pythonfmu's library: it keeps the FMI 2.0 state machine
and the variables' causality, variability and bounds, and refuses what they forbid before it
reaches Python. A refused call changes nothing, and the instance stays usable (the standard lets
a host stop after fmi2Error; this FMU does not require it). No sequence of calls, however wrong,
makes it return fmi2Fatal for a recoverable condition, crash or hang. Messages of status
fmi2Discard and worse are always logged, others only with logging on.</p>
"""

STATE = """
<h3>State</h3>
<p><code>fmi2GetFMUstate</code>/<code>fmi2SetFMUstate</code> and serialization save the whole
internal state (integrator state, time, held inputs, parameters, the model behind the
outputs): a restored instance, or a fresh instance given the serialized state, replays bit for
bit. A serialized state starts with the tag <code>tethersat-state</code>, the format number, the
FMU's GUID and a CRC-32; anything else is refused.</p>
"""

EXAMPLE = """
<h3>Use it from Python (fmpy)</h3>
<pre>
from fmpy import simulate_fmu
res = simulate_fmu("{name}.fmu", stop_time={stop}, output_interval=10.0,
                   start_values={start}, output={out})
</pre>
"""

# Receiving these FMUs: what a team that gets them by mail installs, checks and may be told.
# docs/receiving.md shows the same text, written from here; the messages are the front's own.
RECEIVING_TEXT = (
    "The FMUs run on Linux x86_64 in any CPython 3.{minor} or newer that has the packages in "
    "each FMU's `resources/requirements.txt` (numpy; pymsis too for the Atmosphere). "
    "The binary links no Python: in a Python host (fmpy, libcosimpy, ecospy) the FMU runs in "
    "the host's own interpreter; in any other host (a C master, the FMI Compliance Checker, "
    "Simulink, Dymola, OMSimulator) it loads the Python named by `TETHERSAT_PYTHON`, else "
    "`python3` on `PATH`, and that Python's virtual environment if it is one. That Python "
    "needs its shared library (`libpython3.X.so.1.0`: Debian's `libpython3.X` package, or "
    "pyenv with `PYTHON_CONFIGURE_OPTS=--enable-shared`). Any folder works: non-ASCII, spaces, "
    "`%` and `#` included.",
    (
        (
            "install",
            "`python3 -m pip install -r resources/requirements.txt` (numba, optional, "
            "makes TetherSat about 50 times faster)",
        ),
        (
            "check",
            '`python3 -c "import numpy"` in the Python the host will use (for '
            "the Atmosphere also `import pymsis`)",
        ),
        (
            "choose the Python",
            "`export TETHERSAT_PYTHON=/path/to/venv/bin/python` before "
            "starting a host that is not Python",
        ),
    ),
)

# (the message says, what it means, what to do): every one is logged as fmi2Error, with or
# without logging on, and fmi2Instantiate returns NULL
RECEIVING_MESSAGES = (
    (
        "runs in CPython 3.{minor} or newer and found none: no Python in this process and no "
        "python3 on PATH",
        "the host is not Python and no Python was found",
        "install CPython 3.{minor}+ or set TETHERSAT_PYTHON",
    ),
    (
        "TETHERSAT_PYTHON=... is not a Python that runs",
        "the variable names no interpreter",
        "point it at a python executable",
    ),
    (
        "... is Python 3.9.18; this FMU needs CPython 3.{minor} or newer",
        "the Python found is too old",
        "use a newer one",
    ),
    (
        "... has no shared libpython to load",
        "that Python was built without its shared library",
        "install libpython3.X, or a Python built with --enable-shared",
    ),
    (
        "needs the Python module numpy, which the Python it runs in (...) cannot import",
        "a requirement is missing in that Python",
        "run the pip command the message gives",
    ),
    (
        "fmuResourceLocation ... is not an FMU's resources folder, or holds the resources of the "
        "FMU ...",
        "the host passed another folder than this FMU's resources/",
        "unzip the whole FMU; let the host pass its own resources/ URI",
    ),
    (
        "GUID ... is not this FMU's",
        "modelDescription.xml and the binary come from different builds",
        "unzip the FMU again",
    ),
)


# A self-contained build (tethersat build --self-contained): what its receiver needs and may be
# told. docs/receiving.md shows the same text, written from here.
SELF_CONTAINED_TEXT = (
    "A self-contained build carries its runtime in `resources/runtime/`: CPython's shared "
    "library and the standard modules the FMU imports, numpy (pymsis too for the Atmosphere) "
    "and, for TetherSat, the kernel compiled ahead of time (no numba). The receiver needs "
    "Linux x86_64 with glibc as new as the model description states, and nothing else: no "
    "Python, no packages, no environment variable. In a Python host (fmpy, libcosimpy, "
    "ecospy) the FMU runs in the host's own interpreter, as a plain build does; in any other "
    "host it starts the Python it carries, and every further self-contained FMU in that "
    "process shares it. With logging on, fmi2Instantiate logs which Python the FMU runs in.",
    (
        ("install", "nothing: unzip the FMU, or let the FMI tool do it"),
        (
            "check",
            '`needsExecutionTool="false"` and the description\'s "Self-contained build" '
            "in `modelDescription.xml`; the licences of what it carries are in "
            "`documentation/licenses/`",
        ),
    ),
)
SELF_CONTAINED_MESSAGES = (
    (
        "cannot start the Python it carries: the resources folder is damaged: runtime/... is "
        "missing (or does not have the N bytes)",
        "a file of the runtime is missing or truncated",
        "unzip the whole FMU again",
    ),
    (
        "the Python this FMU carries needs glibc X or newer, and this machine has glibc Y",
        "the machine's Linux is older than the builder's",
        "run it on a newer Linux, or use the plain build with the machine's own Python",
    ),
    (
        "cannot load the Python this FMU carries (...), or the bundled libffi.so.8, ...",
        "a bundled library does not load here; the loader's reason follows",
        "report it with the message",
    ),
    (
        "GUID ... is not this FMU's",
        "modelDescription.xml and the binary come from different builds",
        "unzip the FMU again",
    ),
)


def self_contained_markdown() -> str:
    """The "A self-contained build" section of docs/receiving.md."""
    return _section_markdown(*SELF_CONTAINED_TEXT, SELF_CONTAINED_MESSAGES)


def self_contained_html() -> str:
    """ "Receiving this FMU" of a self-contained build as HTML."""
    return _section_html("Receiving this FMU", *SELF_CONTAINED_TEXT, SELF_CONTAINED_MESSAGES)


def _plain(minor: int):
    """RECEIVING_TEXT and RECEIVING_MESSAGES for CPython 3.minor or newer."""
    intro, steps = RECEIVING_TEXT
    msgs = [(a.format(minor=minor), b, c.format(minor=minor)) for a, b, c in RECEIVING_MESSAGES]
    return intro.format(minor=minor), steps, msgs


def _section_markdown(intro: str, steps, messages) -> str:
    """A receiving section as Markdown: the intro, the steps, the messages' table."""
    lines = [intro, ""] + [f"- **{a}**: {b}" for a, b in steps]
    lines += ["", "| the message says | it means | do |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in messages]
    return "\n".join(lines) + "\n"


def _section_html(title: str, intro: str, steps, messages) -> str:
    """The same section as HTML, under the heading ``title``."""
    items = "".join(f"<li><b>{html.escape(a)}</b>: {_md_code(b)}</li>" for a, b in steps)
    rows = "".join(
        f"<tr><td>{html.escape(a)}</td><td>{html.escape(b)}</td><td>{html.escape(c)}</td></tr>\n"
        for a, b, c in messages
    )
    return (
        f"<h2>{html.escape(title)}</h2>\n<p>{_md_code(intro)}</p>\n<ul>{items}</ul>\n"
        "<p>What a failed fmi2Instantiate logs (always, as fmi2Error):</p>\n"
        f'<table class="prose"><tr><th>the message says</th><th>it means</th><th>do</th></tr>\n'
        f"{rows}</table>"
    )


def _md_code(text: str) -> str:
    """Markdown backticks as HTML code elements, the rest escaped."""
    parts = text.split("`")
    return "".join(
        f"<code>{html.escape(t)}</code>" if k % 2 else html.escape(t) for k, t in enumerate(parts)
    )


def receiving_markdown(minor: int) -> str:
    """The "Receiving these FMUs" section of docs/receiving.md."""
    return _section_markdown(*_plain(minor))


def receiving_html(minor: int, self_contained: bool = False) -> str:
    """ "Receiving these FMUs" as HTML, for CPython 3.minor or newer; for a self-contained
    build what it needs instead (SELF_CONTAINED_TEXT)."""
    if self_contained:
        return self_contained_html()
    return _section_html("Receiving these FMUs", *_plain(minor))


def _range(v) -> str:
    """[lo, hi], (lo, hi], [lo, inf) as the front's messages write it, in the SI unit."""
    if v.min is None and v.max is None:
        return ""
    return interval_text(v.min, v.max, v.min_open)


def _unit(v) -> str:
    """The unit, with its SI factor where it is not 1 (sfu: 1e-22 W/(m2 Hz))."""
    u = v.unit or ""
    factor = UNITS.get(u, {}).get("factor")
    return f"{u} (= {human(factor)} SI)" if factor else ("" if u == "1" else u)


def variables_markdown(name: str) -> str:
    """The FMU's variables as docs/fmus.md lists them: unit, start and range from the schema."""
    rows = "".join(
        f"| `{v.name}` | {v.causality} | {_unit(v)} | "
        f"{'' if v.start is None else human(v.start)} | {_range(v)} |\n"
        for v in SPECS[name]
    )
    return (
        f"<details><summary>{name}: every variable, its unit, start and range</summary>\n\n"
        "| variable | causality | unit | start | range |\n|---|---|---|---|---|\n"
        f"{rows}\n</details>\n"
    )


def index_html(
    name: str, guid: str, package: str, minor: int, kind: str, self_contained: bool = False
) -> str:
    """An FMU's documentation/index.html: what it is, which build (``kind``, the sentence of
    ``build.build_kind``), its variables, what the receiver needs."""
    spec = SPECS[name]
    rows = "".join(
        f"<tr><td><code>{v.name}</code></td><td>{v.causality}</td><td>{v.type}</td>"
        f"<td>{html.escape(_unit(v))}</td><td>{html.escape(v.display_unit or '')}</td>"
        f"<td>{'' if v.start is None else html.escape(human(v.start))}</td>"
        f"<td class=nw>{html.escape(_range(v))}</td><td>{html.escape(v.description)}</td></tr>\n"
        for v in spec
    )
    outs = [v.name for v in spec if v.causality == "output"][:3]
    start = {
        "TetherSat": "{'l_u': 60e3, 'm': 500.0}",
        "Orbit": "{'e0': 1.5e-4}",
        "Atmosphere": "{'model': 1}",
        "Reel": "{'phase_rate': -1e-4}",
    }[name]
    stop = f"{DEFAULT_EXPERIMENTS[name][1]:.2f}"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name} FMU</title>
<style>body{{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em}}
table{{border-collapse:collapse;width:100%}}
td,th{{border:1px solid #999;padding:2px 6px;vertical-align:top;text-align:left}}
td.nw{{white-space:nowrap}} div.wide,pre{{overflow-x:auto}}
img{{float:right;margin-left:1em}}</style>
</head><body>
<img src="../model.png" alt="{name} icon" width="64" height="64">
<h1>{name}</h1>
<p>FMI 2.0 co-simulation FMU, tethersat {__version__}. All quantities in SI units; the display
units (deg, km) are what tools may show.</p>
<p>GUID <code>{guid}</code>; the frozen model is the Python package <code>{package}</code> in
<code>resources/</code>, imported under that private name so that a host's own tethersat
never replaces it.</p>
<p><b>{html.escape(kind)}</b></p>
<h2>Model</h2>
{OVERVIEW[name]}
<h2>Variables</h2>
<div class="wide"><table><tr><th>name</th><th>causality</th><th>type</th><th>unit</th>
<th>display unit</th><th>start</th><th>range</th><th>meaning</th></tr>
{rows}</table></div>
{receiving_html(minor, self_contained)}
{ERRORS}
{host_rules_html().replace("<table>", '<table class="prose">', 1)}
{STATE}
{EXAMPLE.format(name=name, stop=stop, start=start, out=outs)}
</body></html>
"""
