"""SSP 1.0 out and in: a package with the FMUs under resources/ and SystemStructure.ssd with
connectors (typed, with units and descriptions), connections, parameter bindings with units,
element geometry (left to right in signal order, inputs on the left edge, outputs on the
right), the generating tool and date, and the default experiment.

SSP 1.0 has no attribute for the communication step or the co-simulation algorithm: they
travel as an annotation of the ``DefaultExperiment`` (where the standard allows annotations),
type ``org.tethersat.fixedstep``, as plain XML attributes any tool can read. What SSP has no
place for at all (what to record, the plots) travels in a system-level annotation of type
``org.tethersat.experiment`` (JSON), so that ``tethersat run X.ssp`` reproduces the TOML run
exactly; other tools ignore both.

Parameters are bound per component, inline, as SSP 1.0 has them. Every component's
ParameterSet carries the same name, the system's: ecos 0.7.2 reads ParameterSets as
alternatives selected by name (``init(parameter_set=...)``) and applies only the one chosen,
so with one name it applies all of them (docs/fmi-notes.md). Beside the SSD, ``PARAMETERS``
holds the same values as one system-level parameter set, named ``<component>.<parameter>``:
the form fmpy's ``simulate_ssp(parameter_set=...)`` takes, and a file a user can edit.
"""

from __future__ import annotations

import datetime
import json
import zipfile
from pathlib import Path

from fmpy.ssp.ssd import read_ssd
from lxml import etree

from .. import __version__
from ..errors import ScenarioError
from ..fmu.tables import FMU_NAMES, UNITS
from .archive import archive_problem
from .master import Component, Connection, System, check_system, describe, step_order
from .scenario import Scenario, check_physics, check_step_bounds, name_problem, stop_time


def _finite(v) -> float | None:
    """v as a finite float, or None."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if x == x and abs(x) != float("inf") else None


NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
ANNOTATION = "org.tethersat.experiment"
STEP_ANNOTATION = "org.tethersat.fixedstep"
TS_NS = "urn:org.tethersat:experiment"  # our element inside the annotation (lax content)
# element geometry: boxes this wide and high, this far apart, left to right in signal order
BOX_W, BOX_H, BOX_GAP = 120.0, 80.0, 80.0
PARAMETERS = "SystemStructure.ssv"  # every parameter of the system, beside the SSD


def _q(prefix, tag):
    return f"{{{NS[prefix]}}}{tag}"


def _value_element(parent, prefix, typ, value):
    el = etree.SubElement(parent, _q(prefix, typ))
    if typ == "String":
        el.set("value", value)
    else:
        el.set("value", ("true" if value else "false") if typ == "Boolean" else repr(value))
    return el


def _units(parent, prefix: str, units) -> None:
    """A Units element defining each unit by its SI base-unit exponents."""
    el = etree.SubElement(parent, _q(prefix, "Units"))
    for u in sorted(units):
        unit = etree.SubElement(el, _q("ssc", "Unit"), name=u)
        etree.SubElement(
            unit, _q("ssc", "BaseUnit"), **{k: str(e) for k, e in UNITS.get(u, {}).items()}
        )


def _geometry(conns_el, connectors) -> None:
    """Inputs spread down the left edge, outputs down the right (SSP's unit box)."""
    for kind, x in (("input", 0.0), ("output", 1.0)):
        side = [c for c in connectors if c.get("kind") == kind]
        for j, con in enumerate(side):
            geo = etree.Element(_q("ssd", "ConnectorGeometry"), x=repr(x))
            geo.set("y", repr(round(1.0 - (j + 1) / (len(side) + 1), 6)))
            con.append(geo)


def _parameter_set(name: str, components, prefix: bool):
    """An SSV ParameterSet of (component, parameters, model description) triples, the names
    qualified as <component>.<parameter> when prefix (a system-level set), with its Units."""
    ps = etree.Element(_q("ssv", "ParameterSet"), nsmap=NS, version="1.0", name=name)
    params = etree.SubElement(ps, _q("ssv", "Parameters"))
    units = set()
    for comp, values, md in components:
        vars_ = {v.name: v for v in md.modelVariables}
        for pname, value in values.items():
            p = etree.SubElement(
                params, _q("ssv", "Parameter"), name=f"{comp}.{pname}" if prefix else pname
            )
            el = _value_element(p, "ssv", vars_[pname].type, value)
            if vars_[pname].type == "Real" and vars_[pname].unit:
                el.set("unit", vars_[pname].unit)
                units.add(vars_[pname].unit)
    if units:  # SSV: a value's unit is defined in its own file's Units
        _units(ps, "ssv", units)
    return ps


def export_ssp(sc: Scenario, target: Path) -> Path:
    """Write ``target`` (.ssp) from a loaded scenario.

    Args:
        sc: the scenario.
        target: the .ssp file to write.

    Returns:
        Path: target.
    """

    root = etree.Element(
        _q("ssd", "SystemStructureDescription"), nsmap=NS, version="1.0", name=sc.name
    )
    root.set("description", sc.description) if sc.description else None
    root.set("generationTool", f"tethersat {__version__}")
    now = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)
    root.set("generationDateAndTime", now.isoformat().replace("+00:00", "Z"))
    system = etree.SubElement(root, _q("ssd", "System"), name=sc.name)
    elements = etree.SubElement(system, _q("ssd", "Elements"))
    used_units = set()
    sources = {}
    column = {n: j for j, n in enumerate(step_order(sc.system))}
    for c in sc.system.components:
        md = describe(c.fmu)
        src = f"resources/{Path(c.fmu).name}"
        sources[src] = c.fmu
        comp = etree.SubElement(
            elements,
            _q("ssd", "Component"),
            name=c.name,
            type="application/x-fmu-sharedlibrary",
            source=src,
        )
        conns = etree.SubElement(comp, _q("ssd", "Connectors"))
        for v in md.modelVariables:
            if v.causality not in ("input", "output", "parameter"):
                continue
            kind = v.causality
            con = etree.SubElement(conns, _q("ssd", "Connector"), name=v.name, kind=kind)
            if v.description:
                con.set("description", v.description)
            t = etree.SubElement(con, _q("ssc", v.type))
            if v.type == "Real" and v.unit:
                t.set("unit", v.unit)
                used_units.add(v.unit)
        _geometry(conns, list(conns))
        x1 = column[c.name] * (BOX_W + BOX_GAP)
        etree.SubElement(
            comp,
            _q("ssd", "ElementGeometry"),
            x1=repr(x1),
            y1="0.0",
            x2=repr(x1 + BOX_W),
            y2=repr(BOX_H),
        )
        if c.parameters:
            pb = etree.SubElement(comp, _q("ssd", "ParameterBindings"))
            b = etree.SubElement(pb, _q("ssd", "ParameterBinding"))
            pv = etree.SubElement(b, _q("ssd", "ParameterValues"))
            pv.append(_parameter_set(sc.name, [(c.name, c.parameters, md)], prefix=False))
    cons = etree.SubElement(system, _q("ssd", "Connections")) if sc.system.connections else None
    for con in sc.system.connections:
        etree.SubElement(
            cons,
            _q("ssd", "Connection"),
            startElement=con.src,
            startConnector=con.src_var,
            endElement=con.dst,
            endConnector=con.dst_var,
        )
    _units(root, "ssd", used_units)
    exp = etree.SubElement(
        root, _q("ssd", "DefaultExperiment"), startTime="0.0", stopTime=repr(sc.stop_s)
    )
    step = etree.SubElement(
        etree.SubElement(exp, _q("ssd", "Annotations")),
        _q("ssc", "Annotation"),
        type=STEP_ANNOTATION,
    )
    etree.SubElement(
        step,
        f"{{{TS_NS}}}FixedStep",
        nsmap={"ts": TS_NS},
        communicationStepSize=repr(sc.step_s),
        unit="s",
        algorithm=sc.algorithm,
    )
    ann = etree.SubElement(
        etree.SubElement(root, _q("ssd", "Annotations")), _q("ssc", "Annotation"), type=ANNOTATION
    )
    payload = etree.SubElement(ann, f"{{{TS_NS}}}Experiment", nsmap={"ts": TS_NS})
    payload.text = etree.CDATA(
        json.dumps(
            {
                "output_every": sc.output_every,
                "order": sc.order,
                "record": sc.record,
                "plots": sc.plots,
                "description": sc.description,
            }
        )
    )
    ssv = _parameter_set(
        sc.name, [(c.name, c.parameters, describe(c.fmu)) for c in sc.system.components], True
    )
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
        for arc, tree in (("SystemStructure.ssd", root), (PARAMETERS, ssv)):
            z.writestr(
                arc, etree.tostring(tree, pretty_print=True, xml_declaration=True, encoding="UTF-8")
            )
        for arc, path in sources.items():
            z.write(path, arc)
    return target


def validate_ssp(path: Path) -> None:
    """Validate against the SSP 1.0 schema shipped with fmpy (raises on a problem).

    Args:
        path: the .ssp file.
    """

    read_ssd(str(path), validate=True)


def _parse_value(el):
    typ = etree.QName(el).localname
    v = el.get("value")
    if typ == "Boolean":
        return v == "true"
    if typ == "Integer":
        return int(v)
    if typ == "String":
        return v
    return float(v)


def load_ssp(path: Path, workdir: Path) -> Scenario:
    """An SSP (from export_ssp or any SSP 1.0 with inline parameter values) as a Scenario, its
    files unpacked into workdir (the caller's scratch folder).

    Args:
        path: the .ssp file.
        workdir: where its files are unpacked.

    Returns:
        Scenario: the checked scenario.
    """
    path = Path(path)
    bad = archive_problem(path)
    if bad:
        raise ScenarioError([bad])
    try:
        validate_ssp(path)
    except Exception as exc:
        raise ScenarioError([f"{path}: not a valid SSP 1.0 package: {exc}"]) from exc
    workdir = Path(workdir)
    with zipfile.ZipFile(path) as z:
        z.extractall(workdir)
    root = etree.parse(str(workdir / "SystemStructure.ssd")).getroot()
    system = root.find("ssd:System", NS)
    problems: list[str] = []
    comps, fmu_names = [], {}
    resources = (workdir / "resources").resolve()
    for c in system.findall("ssd:Elements/ssd:Component", NS):
        name, src = c.get("name"), c.get("source") or ""
        fmu = (workdir / src).resolve()
        # an FMU of the package, never one elsewhere on the machine (absolute or ../)
        if Path(src).is_absolute() or resources not in fmu.parents or fmu.suffix != ".fmu":
            problems.append(
                f"{path}: component {name!r}: source {src!r} must be an .fmu inside "
                f"the package's resources/"
            )
            continue
        if not fmu.is_file():
            problems.append(f"{path}: component {name!r}: source {src!r} is not in the package")
            continue
        bad = archive_problem(fmu)
        if bad:
            problems.append(f"{path}: component {name!r}: source {src!r}: {bad.partition(': ')[2]}")
            continue
        params = {p.get("name"): _parse_value(p[0]) for p in c.findall(".//ssv:Parameter", NS)}
        comps.append(Component(name, fmu, params))
        try:
            ident = describe(fmu).coSimulation.modelIdentifier
        except Exception as exc:  # not an FMU fmpy can read
            problems.append(f"{path}: component {name!r}: cannot read {src}: {exc}")
            continue
        fmu_names[name] = ident if ident in FMU_NAMES else None
    cons = [
        Connection(
            x.get("startElement"),
            x.get("startConnector"),
            x.get("endElement"),
            x.get("endConnector"),
        )
        for x in system.findall("ssd:Connections/ssd:Connection", NS)
    ]
    exp = root.find("ssd:DefaultExperiment", NS)
    stop = _finite(exp.get("stopTime")) if exp is not None else None
    if stop is None or stop <= 0:
        problems.append(
            f"{path}: DefaultExperiment/stopTime must be a finite number > 0 s, got "
            f"{None if exp is None else exp.get('stopTime')!r}"
        )
    else:  # the scenario's bound on the duration
        stop_time(problems, f"{path}: DefaultExperiment", {"stop_s": stop}, comps)
    meta = {
        "step_s": 10.0,
        "algorithm": "gauss-seidel",
        "output_every": 1,
        "record": [],
        "plots": [],
        "description": root.get("description", ""),
        "order": None,
    }
    for a in root.findall("ssd:Annotations/ssc:Annotation", NS):
        if a.get("type") == ANNOTATION:
            try:
                meta.update(json.loads(a.find(f"{{{TS_NS}}}Experiment").text))
            except (AttributeError, TypeError, ValueError) as exc:
                problems.append(f"{path}: annotation {ANNOTATION}: not the JSON we write: {exc}")
    for a in root.findall("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation", NS):
        fixed = a.find(f"{{{TS_NS}}}FixedStep") if a.get("type") == STEP_ANNOTATION else None
        if fixed is not None:
            meta["step_s"] = fixed.get("communicationStepSize")
            meta["algorithm"] = fixed.get("algorithm", meta["algorithm"])
    step = _finite(meta["step_s"])
    if step is None or step <= 0:
        problems.append(
            f"{path}: annotation {STEP_ANNOTATION}: communicationStepSize must be a finite "
            f"number > 0 s, "
            f"got {meta['step_s']!r}"
        )
    system_ = System(comps, cons)
    if not problems:  # the checks of a TOML scenario: check accepts only what run accepts
        ours = {n for n, fmu in fmu_names.items() if fmu is not None}
        problems += [
            p.replace("system: ", f"{path}: ") for p in check_system(system_, "system", own=ours)
        ]
        problems += check_physics(str(path), system_, fmu_names)
    if not problems and stop is not None and step is not None:
        problems += check_step_bounds(str(path), system_, fmu_names, step)
    bad_name = name_problem(root.get("name"))
    if bad_name:  # the SSD's name names the output folder as a TOML name does
        problems.append(f"{path}: SystemStructureDescription name: {bad_name}")
    if problems or stop is None or step is None:
        raise ScenarioError(problems)
    return Scenario(
        path,
        root.get("name"),
        meta["description"],
        system_,
        stop,
        step,
        meta["algorithm"],
        int(meta["output_every"]),
        list(meta["record"]),
        list(meta["plots"]),
        fmu_names,
        (workdir / "SystemStructure.ssd").read_text(),
        meta["order"] if isinstance(meta["order"], list) else None,
    )
