"""modelDescription.xml (FMI 2.0) of an :class:`underact.fmu.spec.FmuSpec`: deterministic text, no timestamp.

The GUID comes from the inputs' hashes (:meth:`FmuSpec.guid`); units are the model's parameter units, each
declared once under UnitDefinitions (sorted); ModelStructure lists every output, every state derivative and the
initial unknowns FMI 2.0 requires (outputs and derivatives that are calculated, calculated parameters).
"""

from __future__ import annotations

from underact.base import text
from underact.fmu.spec import FmuSpec, Variable


def _attrs(pairs: list[tuple[str, str | None]]) -> str:
    return "".join(f' {k}="{text.xml(v)}"' for k, v in pairs if v is not None)


def _variable(v: Variable, index_of: dict[str, int]) -> str:
    head = _attrs([("name", v.name), ("valueReference", str(v.vr)), ("description", v.description),
                   ("causality", v.causality), ("variability", v.variability), ("initial", v.initial)])
    if v.type == "Real":
        inner = _attrs([("unit", v.unit), ("start", v.start),
                        ("derivative", str(index_of[v.derivative_of]) if v.derivative_of else None)])
        return f"    <ScalarVariable{head}>\n      <Real{inner}/>\n    </ScalarVariable>"
    if v.type == "Enumeration":
        inner = _attrs([("declaredType", v.declared_type), ("start", v.start)])
        return f"    <ScalarVariable{head}>\n      <Enumeration{inner}/>\n    </ScalarVariable>"
    return f"    <ScalarVariable{head}>\n      <{v.type}{_attrs([('start', v.start)])}/>\n    </ScalarVariable>"


def model_description(spec: FmuSpec, guid: str, *, tool: str, sources: tuple[str, ...] = ()) -> str:
    """The text of modelDescription.xml; ``sources``: the C files under sources/ (a source FMU's SourceFiles)."""
    index_of = {v.name: i + 1 for i, v in enumerate(spec.variables)}
    ident = spec.identifier
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<fmiModelDescription" + _attrs([
                 ("fmiVersion", "2.0"), ("modelName", ident), ("guid", guid), ("description", spec.description),
                 ("generationTool", tool), ("variableNamingConvention", "structured"),
                 ("numberOfEventIndicators", "0")]) + ">"]
    files = ["    <SourceFiles>", *(f"      <File{_attrs([('name', f)])}/>" for f in sources), "    </SourceFiles>"] \
        if sources else []
    interfaces = [("ModelExchange", _attrs([("modelIdentifier", ident)]))] if spec.model_exchange else []
    interfaces.append(("CoSimulation", _attrs([("modelIdentifier", ident),
                                               ("canHandleVariableCommunicationStepSize", "true")])))
    for tag, attrs in interfaces:
        lines += [f"  <{tag}{attrs}>", *files, f"  </{tag}>"] if files else [f"  <{tag}{attrs}/>"]
    units = sorted({v.unit for v in spec.variables if v.unit})
    if units:
        lines += ["  <UnitDefinitions>", *(f"    <Unit{_attrs([('name', u)])}/>" for u in units),
                  "  </UnitDefinitions>"]
    if spec.enum_types:
        lines.append("  <TypeDefinitions>")
        for t in spec.enum_types:
            lines += [f"    <SimpleType{_attrs([('name', t.name)])}>", "      <Enumeration>",
                      *(f"        <Item{_attrs([('name', n), ('value', str(val)), ('description', d)])}/>"
                        for n, val, d in t.items),
                      "      </Enumeration>", "    </SimpleType>"]
        lines.append("  </TypeDefinitions>")
    lines.append("  <DefaultExperiment" + _attrs([("startTime", "0.0"), ("stopTime", repr(float(spec.stop_time))),
                                                  ("stepSize", repr(float(spec.step)))]) + "/>")
    lines.append("  <ModelVariables>")
    lines += [_variable(v, index_of) for v in spec.variables]
    lines.append("  </ModelVariables>")
    outputs = [index_of[v.name] for v in spec.variables if v.causality == "output"]
    ders = [index_of[v.name] for v in spec.variables if v.derivative_of]
    initial = sorted({index_of[v.name] for v in spec.variables
                      if (v.causality == "output" and v.initial in ("calculated", "approx"))
                      or v.causality == "calculatedParameter" or (v.derivative_of and v.initial == "calculated")})
    lines.append("  <ModelStructure>")
    for tag, idx in (("Outputs", outputs), ("Derivatives", ders), ("InitialUnknowns", initial)):
        if idx:
            lines += [f"    <{tag}>", *(f'      <Unknown index="{i}"/>' for i in idx), f"    </{tag}>"]
    lines += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)
