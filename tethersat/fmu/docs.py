"""documentation/index.html of each FMU, generated from the variable tables."""
from __future__ import annotations

import html

from .interface import SPECS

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
<p>Time is in seconds, t = 0 at perigee and at the ascending node; &omega; = sqrt(&mu;/R0<sup>3</sup>).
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
    "Atmosphere": """
<p>Density &rho;(h) and its gradient d&rho;/dh at a geometric altitude h. Model 1 is the U.S.
Standard Atmosphere 1976, 80-1000 km: ln &rho; is a C2 cubic spline on a 1-km table that passes
through the standard's published values, so the log-gradient d ln &rho;/dh that drives the
tether's aerodynamic instability is continuous. Model 2 is &rho;0 exp(-(h - h0)/H), valid
80-1000 km. Outputs follow the altitude input at once (direct feedthrough). An altitude outside
the valid range sets the outputs to NaN and the next doStep returns fmi2Discard with the reason
in the log.</p>
""",
}

ERRORS = """
<h3>Errors</h3>
<p>A parameter out of range fails <code>fmi2ExitInitializationMode</code> with a logged message
naming the parameter, its value and the allowed range. A failure while stepping (the subsatellite
outside the atmosphere's valid range, a NaN input) makes <code>fmi2DoStep</code> return
fmi2Discard with the reason logged; the state stays at the start of the failed step. Messages
reach the host only with logging on (fmpy: <code>debug_logging=True</code>).
pythonfmu reports errors during initialization as fmi2Fatal (it cannot return fmi2Error).</p>
<h3>State</h3>
<p><code>fmi2GetFMUstate</code>/<code>fmi2SetFMUstate</code> and serialization save the whole
internal state (integrator state, time, held inputs): a restored instance replays bit for bit.</p>
"""

EXAMPLE = """
<h3>Use it from Python (fmpy)</h3>
<pre>
from fmpy import simulate_fmu
res = simulate_fmu("{name}.fmu", stop_time={stop}, output_interval=10.0,
                   start_values={start}, output={out})
</pre>
<h3>What a host needs</h3>
<p>This is a pythonfmu FMU: its binary embeds the CPython interpreter it was built with
(Python 3.{minor}, whose shared libpython the binary finds by itself through
<code>binaries/linux64/libtethersat_pyshim.so</code>) and runs the Python model frozen in
<code>resources/</code>. That interpreter must find numpy and scipy
(<code>resources/requirements.txt</code>):</p>
<ol><li>install them into that Python or a virtual environment made from it:
<code>python3 -m pip install -r resources/requirements.txt</code> (or <code>pythonfmu deploy -f
{name}.fmu</code>);</li>
<li>put that Python's <code>python3</code> (a virtual environment's <code>bin/</code>) first on
<code>PATH</code> before starting the host. Do not set <code>PYTHONHOME</code>; no
<code>LD_PRELOAD</code> is needed.</li></ol>
<p>This works in Python hosts (fmpy, libcosimpy) and in hosts that are not Python (a C
master, the FMI Compliance Checker, commercial tools).</p>
"""


def index_html(name: str) -> str:
    import sys
    spec = SPECS[name]
    rows = "".join(
        f"<tr><td><code>{v.name}</code></td><td>{v.causality}</td><td>{v.type}</td>"
        f"<td>{html.escape(v.unit or '')}</td><td>{'' if v.start is None else v.start}</td>"
        f"<td>{'' if v.min is None else v.min}</td><td>{'' if v.max is None else v.max}</td>"
        f"<td>{html.escape(v.description)}</td></tr>\n" for v in spec)
    outs = [v.name for v in spec if v.causality == "output"][:3]
    start = {"TetherSat": "{'l_u': 60e3, 'm': 500.0}", "Orbit": "{'e0': 1.5e-4}",
             "Atmosphere": "{'model': 1}"}[name]
    stop = {"TetherSat": "58402.92", "Orbit": "5309.36", "Atmosphere": "1.0"}[name]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name} FMU</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:2px 6px;vertical-align:top}}</style>
</head><body>
<h1>{name}</h1>
<p>FMI 2.0 co-simulation FMU, part of tethersat. All quantities in SI units.</p>
<h2>Model</h2>
{OVERVIEW[name]}
<h2>Variables</h2>
<table><tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>min</th>
<th>max</th><th>meaning</th></tr>
{rows}</table>
{ERRORS}
{EXAMPLE.format(name=name, stop=stop, start=start, out=outs, minor=sys.version_info.minor)}
</body></html>
"""
