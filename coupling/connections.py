"""Connections between component ports, as a scene declares them: "ship.velocity -> sph.hull.velocity".

Each side is component.port, split at the first dot, so port names may hold dots (the SPH
component's ports are <group>.<quantity>, e.g. "hull.force"). Loading checks that both
components and ports exist, that the left side is an output and the right side an input, that
units (up to spelling, coupling.units) and sizes agree, that no input is fed twice, and that every
required input is fed. Each failure is a one-line SceneError naming the file and the entry.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from coupling.component import Component, Port
from coupling.units import same_unit
from sph_core.schema import SceneError

ARROW = "->"
FORM = "expected 'component.port -> component.port'"


@dataclass(frozen=True)
class Connection:
    """An output port feeding an input port; unit and size are the ports' (equal) ones."""

    source: str  # component name
    source_port: str
    target: str  # component name
    target_port: str
    unit: str
    size: int
    must_be_finite = True  # a non-finite value would reach the target

    @property
    def label(self) -> str:
        """Name of the exchanged signal, e.g. "ship.velocity->sph.hull.velocity" (its dataset name)."""
        return f"{self.source}.{self.source_port}->{self.target}.{self.target_port}"


@dataclass(frozen=True)
class Probe:
    """An output recorded at every exchange without feeding an input, e.g. a wave gauge."""

    source: str  # component name
    source_port: str
    unit: str
    size: int
    must_be_finite = False  # nan is a fair reading (a gauge above a dry bed)

    @property
    def label(self) -> str:
        """Dataset name: "sph.gauge_14m"."""
        return f"{self.source}.{self.source_port}"


def split_endpoint(text: str) -> tuple[str, str] | None:
    """("ship", "velocity") for "ship.velocity", ("sph", "hull.force") for "sph.hull.force"; None if malformed."""
    component, dot, port = text.strip().partition(".")
    if not dot or not component or not port or any(c.isspace() for c in text.strip()):
        return None
    return component, port


def _port_list(ports: Sequence[Port]) -> str:
    outs = ", ".join(sorted(p.name for p in ports if p.direction == "out")) or "none"
    ins = ", ".join(sorted(p.name for p in ports if p.direction == "in")) or "none"
    return f"outputs: {outs}; inputs: {ins}"


def _entry_error(source: str, key: str, k: int, entry: Any, why: str) -> SceneError:
    return SceneError(f"{source}: {key}[{k}] = {entry!r}: {why}")


def _endpoints(entry: Any, ports: Mapping[str, Mapping[str, Port]]) -> list[tuple[str, Port]]:
    """[(component, output port), (component, input port)] of one entry; ValueError says why not."""
    if not isinstance(entry, str) or entry.count(ARROW) != 1:
        raise ValueError(FORM)
    ends = []
    for side, text, direction in zip(("left", "right"), entry.split(ARROW), ("out", "in")):
        endpoint = split_endpoint(text)
        if endpoint is None:
            raise ValueError(f"{side} side {text.strip()!r} is not component.port; {FORM}")
        component, port_name = endpoint
        if component not in ports:
            raise ValueError(f"no component {component!r} (components: {', '.join(ports) or 'none'})")
        port = ports[component].get(port_name)
        if port is None:
            raise ValueError(f"component {component!r} has no port {port_name!r} "
                             f"({_port_list(list(ports[component].values()))})")
        if port.direction != direction:
            role = {"in": "an input", "out": "an output"}
            raise ValueError(f"{component}.{port_name} is {role[port.direction]}; "
                             f"the {side} side must be {role[direction]} (output -> input)")
        ends.append((component, port))
    (src, out_port), (dst, in_port) = ends
    if not same_unit(out_port.unit, in_port.unit):
        raise ValueError(f"units differ: {src}.{out_port.name} is in {out_port.unit!r}, "
                         f"{dst}.{in_port.name} in {in_port.unit!r}")
    if out_port.size != in_port.size:
        raise ValueError(f"sizes differ: {src}.{out_port.name} carries {out_port.size} value(s), "
                         f"{dst}.{in_port.name} takes {in_port.size}")
    return ends


def parse_records(entries: Any, components: Mapping[str, Component], source: str,
                  key: str = "coupling.record") -> list[Probe]:
    """The outputs a scene asks to record ("component.port", each an output port, once)."""
    if not isinstance(entries, list):
        raise SceneError(f"{source}: {key} = {entries!r}: expected a list of 'component.port' strings")
    ports = {name: {p.name: p for p in c.ports()} for name, c in components.items()}
    probes: list[Probe] = []
    for k, entry in enumerate(entries):
        endpoint = split_endpoint(entry) if isinstance(entry, str) else None
        if endpoint is None:
            raise _entry_error(source, key, k, entry, "expected 'component.port'")
        component, port_name = endpoint
        if component not in ports:
            raise _entry_error(source, key, k, entry, f"no component {component!r} "
                               f"(components: {', '.join(ports) or 'none'})")
        port = ports[component].get(port_name)
        if port is None or port.direction != "out":
            raise _entry_error(source, key, k, entry, f"component {component!r} has no output "
                               f"{port_name!r} ({_port_list(list(ports[component].values()))})")
        probe = Probe(component, port.name, port.unit, port.size)
        if probe in probes:
            raise _entry_error(source, key, k, entry, "recorded twice")
        probes.append(probe)
    return probes


def parse_connections(
    entries: Any, components: Mapping[str, Component], source: str, key: str = "connections"
) -> list[Connection]:
    """Check the scene's connection strings against the components' ports; return the connections."""
    if not isinstance(entries, list):
        raise SceneError(f"{source}: {key} = {entries!r}: expected a list of strings, each {FORM}")
    ports = {name: {p.name: p for p in c.ports()} for name, c in components.items()}
    connections: list[Connection] = []
    fed_by: dict[tuple[str, str], int] = {}  # input -> index of the entry that feeds it
    for k, entry in enumerate(entries):
        try:
            (src, out_port), (dst, in_port) = _endpoints(entry, ports)
        except ValueError as e:
            raise _entry_error(source, key, k, entry, str(e)) from None
        if (dst, in_port.name) in fed_by:
            j = fed_by[(dst, in_port.name)]
            raise _entry_error(source, key, k, entry,
                               f"input {dst}.{in_port.name} is already fed by {key}[{j}] = {entries[j]!r}")
        fed_by[(dst, in_port.name)] = k
        connections.append(Connection(src, out_port.name, dst, in_port.name, in_port.unit, in_port.size))

    for name, component_ports in ports.items():
        for port in component_ports.values():
            if port.direction == "in" and port.required and (name, port.name) not in fed_by:
                raise SceneError(f"{source}: {key}: required input {name}.{port.name} [{port.unit}] "
                                 f"is not connected (add '<component>.<output> -> {name}.{port.name}')")
    return connections
