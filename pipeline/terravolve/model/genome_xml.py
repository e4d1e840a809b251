"""Genome files: versioned XML, written canonically and read with defusedxml.

Version 1::

    <genome version="1" id="g0000-03" generation="0" profile="experiment1">
      <origin kind="random" seed="7" />
      <genes>
        <gene name="sun_elevation" code="128" value="45.1765" min="0" max="90" />
        <gene name="sand_r" code="0" value="194" static="true" />
        ...
      </genes>
    </genome>

A bred genome's origin lists its parents and the operators applied::

    <origin kind="bred" seed="123">
      <parent id="g0000-04" /><parent id="g0000-11" />
      <operation name="crossover" kind="per-gene" cuts="3,0,7,..." />
      <operation name="mutation" bits="sun_heading:2" />
    </origin>

A branch (``terravolve branch``, ``init --from``) copies a genome from outside the
run; its origin names that genome's id and the run folder it is in (or, for a
genome file outside any run, the file), by absolute path::

    <origin kind="branch" run="/home/me/runs/first">
      <parent id="g0003-07" />
    </origin>

The ``run`` and ``file`` attributes belong to kind ``branch`` only. Files of
terravolve versions before branching never hold them and read as before; a
terravolve that predates branching refuses a branch's file, naming the unknown
attribute (version 1 refuses what it does not define, never ignores it).

Version 2 is version 1 with more genes: a profile may add genes beyond the paper's 20
(genes.EXTRA_GENES: terrain_seed, terrain_octaves, terrain_roughness, ridge_sharpness,
camera_heading, camera_height), and its genomes carry them as more ``<gene>`` elements of
the same form, after the 20, in canonical order::

    <genome version="2" id="g0000-03" generation="0" profile="explorer">
      <origin kind="random" seed="7" />
      <genes>
        <gene name="sun_elevation" code="128" value="45.1765" min="0" max="90" />
        ...
        <gene name="grass_b" code="12" value="12" min="0" max="255" />
        <gene name="terrain_seed" code="200" value="200" min="0" max="255" />
        <gene name="camera_height" code="40" value="1301.96" min="800" max="4000" />
      </genes>
    </genome>

Version 3 is version 2 with colours in HSL: a profile may give a material's colour as hue,
saturation and lightness (genes.COLOUR_SPACES; the landscape profile does), and its genomes
carry those three genes in place of the material's R, G and B, still bounded 8-bit codes of
the same form; the colour is what they decode to (genes.hsl_to_rgb)::

    <genome version="3" id="g0000-03" generation="0" profile="landscape">
      ...
        <gene name="grass_hue" code="40" value="41.6471" min="28" max="115" />
        <gene name="grass_saturation" code="255" value="0.5" min="0.2" max="0.5" />
        <gene name="grass_lightness" code="0" value="0.18" min="0.18" max="0.42" />
      ...
    </genome>

A genome is written in the lowest version that holds it: 3 when a colour is in HSL, else 2
when it has an extra gene, else 1, so a genome of the paper's 20 genes (experiment1,
experiment2) is a version 1 file, byte for byte as before, and an explorer genome a version 2
one. Files of versions 1 and 2 are read as always; an extra gene in a version 1 file, an HSL
gene in a file before version 3, a material whose genes are part RGB and part HSL, a gene no
version defines, or a version above 3 is refused, naming the file.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NoReturn

import defusedxml.ElementTree as SafeET
from defusedxml import DefusedXmlException

from terravolve.core import atomic
from terravolve.core.errors import GenomeError, InputError, shown
from terravolve.core.paths import ID_PATTERN, genome_file_in, parse_genome_id
from terravolve.model.genes import (
    CODE_MAX,
    COLOURS,
    EXTRA_GENE_NAMES,
    KNOWN_GENES,
    SCALAR_NAMES,
    GeneSpec,
    base_gene_names,
    canonical_names,
    colour_genes,
    colour_range_problem,
    colour_space,
    format_value,
    is_colour,
    is_hsl,
    spec_problem,
    values_agree,
)
from terravolve.model.genome import ORIGIN_KINDS, Genome, Operation, Origin

#: The version of a genome of the paper's 20 genes, of one with extra genes, and of one
#: with a colour in HSL (with or without extra genes).
FORMAT_VERSION = 1
EXTRA_GENES_VERSION = 2
HSL_COLOURS_VERSION = 3
KNOWN_VERSIONS = (1, 2, 3)


def format_version(genome: Genome) -> int:
    """The lowest version that holds a genome: 3 with an HSL colour, 2 with extra genes, else 1."""
    if genome.hsl_colours:
        return HSL_COLOURS_VERSION
    return EXTRA_GENES_VERSION if genome.extra_genes else FORMAT_VERSION


def genome_to_xml(genome: Genome) -> bytes:
    """The canonical bytes of a genome file (same genome, same bytes)."""
    root = ET.Element("genome", {
        "version": str(format_version(genome)),
        "id": genome.id,
        "generation": str(genome.generation),
        "profile": genome.profile,
    })
    origin_attrs = {"kind": genome.origin.kind}
    if genome.origin.seed is not None:
        origin_attrs["seed"] = str(genome.origin.seed)
    if genome.origin.source_run is not None:
        origin_attrs["run"] = genome.origin.source_run
    if genome.origin.source_file is not None:
        origin_attrs["file"] = genome.origin.source_file
    origin = ET.SubElement(root, "origin", origin_attrs)
    for parent in genome.origin.parents:
        ET.SubElement(origin, "parent", {"id": parent})
    for op in genome.origin.operations:
        ET.SubElement(origin, "operation", {"name": op.name, **dict(op.params)})
    genes = ET.SubElement(root, "genes")
    for spec, code in zip(genome.specs, genome.codes, strict=True):
        value = format_value(genome.values[spec.name])
        attrs = {"name": spec.name, "code": str(code), "value": value}
        if spec.static:
            attrs["static"] = "true"
        else:
            attrs["min"] = format_value(spec.minimum)
            attrs["max"] = format_value(spec.maximum)
        ET.SubElement(genes, "gene", attrs)
    ET.indent(root)
    text: bytes = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    return text + b"\n"


def write_genome(genome: Genome, folder: Path) -> Path:
    """Write ``<folder>/<id>.xml`` atomically; returns the path."""
    path = genome_file_in(folder, genome.id)
    atomic.write_bytes(path, genome_to_xml(genome))
    return path


def _attr(element: ET.Element, name: str, path: Path) -> str:
    value = element.get(name)
    if value is None:
        raise GenomeError(f"<{element.tag}> lacks the {name!r} attribute", path)
    return value


def _int(text: str, what: str, path: Path) -> int:
    try:
        return int(text)
    except ValueError:
        raise GenomeError(f"{what} must be an integer, not {shown(text)}", path) from None


def _float(text: str, what: str, path: Path) -> float:
    try:
        value = float(text)
    except ValueError:
        raise GenomeError(f"{what} must be a number, not {shown(text)}", path) from None
    if not math.isfinite(value):
        raise GenomeError(f"{what} must be a finite number, not {shown(text)}", path)
    return value


#: The attributes version 1 defines on each element (``operation`` records an operator's
#: parameters, so it takes any attribute with a plain name), and the children it allows.
ATTRIBUTES: dict[str, frozenset[str]] = {
    "genome": frozenset({"version", "id", "generation", "profile"}),
    "origin": frozenset({"kind", "seed", "run", "file"}),
    "parent": frozenset({"id"}),
    "genes": frozenset(),
    "gene": frozenset({"name", "code", "value", "min", "max", "static"}),
}
CHILDREN: dict[str, frozenset[str]] = {
    "genome": frozenset({"origin", "genes"}),
    "origin": frozenset({"parent", "operation"}),
    "genes": frozenset({"gene"}),
    "gene": frozenset(), "parent": frozenset(), "operation": frozenset(),
}
PARAMETER_NAME = re.compile(r"[a-z][a-z0-9_-]{0,40}")
#: No genome file needs more (one is about 2.5 KiB); a larger one is refused unread.
MAX_GENOME_BYTES = 64 * 1024


def _check_structure(element: ET.Element, path: Path) -> None:
    """GenomeError for any element or attribute the format does not define (the same in versions 1 and 2)."""
    allowed = CHILDREN[element.tag]
    for child in element:
        if not isinstance(child.tag, str) or child.tag not in allowed:
            where = f"<{element.tag}>"
            raise GenomeError(f"unknown element <{child.tag}> in {where} (the format defines "
                              f"{', '.join(f'<{t}>' for t in sorted(allowed)) or 'no children'} there)",
                              path)
        _check_structure(child, path)
    if element.tag == "operation":
        unknown = [k for k in element.attrib if PARAMETER_NAME.fullmatch(k) is None]
    else:
        unknown = sorted(set(element.attrib) - ATTRIBUTES[element.tag])
    if unknown:
        raise GenomeError(f"unknown attribute {unknown[0]!r} on <{element.tag}>", path)
    if element.tag == "gene" and element.get("static") not in (None, "true"):
        raise GenomeError(f"gene {element.get('name')}: static must be \"true\" or absent, "
                          f"not {element.get('static')!r}", path)
    if element.tag == "gene" and element.get("static") == "true" and (
            "min" in element.attrib or "max" in element.attrib):
        raise GenomeError(f"gene {element.get('name')} is static: it has no min or max", path)


def _parse_gene(element: ET.Element, version: int, path: Path) -> tuple[GeneSpec, int]:
    name = _attr(element, "name", path)
    if name not in KNOWN_GENES:
        raise GenomeError(f"unknown gene {shown(name)}", path)
    if name in EXTRA_GENE_NAMES and version < EXTRA_GENES_VERSION:
        raise GenomeError(f"gene {name} is an extra gene: it needs genome format version "
                          f"{EXTRA_GENES_VERSION}, and this file is version {version}", path)
    if is_hsl(name) and version < HSL_COLOURS_VERSION:
        raise GenomeError(f"gene {name} is an HSL colour gene: it needs genome format version "
                          f"{HSL_COLOURS_VERSION}, and this file is version {version}", path)
    code = _int(_attr(element, "code", path), f"gene {name}: code", path)
    if not 0 <= code <= CODE_MAX:
        raise GenomeError(f"gene {name}: code {code} is outside 0..{CODE_MAX}", path)
    value = _float(_attr(element, "value", path), f"gene {name}: value", path)
    if element.get("static") == "true":
        if code != 0:
            raise GenomeError(f"gene {name} is static: its code must be 0, not {code}", path)
        if is_colour(name) and not (0 <= value <= 255):
            raise GenomeError(f"static colour {name} must lie in 0..255, not {value:g}", path)
        spec = GeneSpec(name, value, value, static=True)
        problem = spec_problem(spec) or colour_range_problem(spec)
        if problem:
            raise GenomeError(f"gene {name}: {problem}", path)
        return spec, code
    low = _float(_attr(element, "min", path), f"gene {name}: min", path)
    high = _float(_attr(element, "max", path), f"gene {name}: max", path)
    spec = GeneSpec(name, low, high)
    problem = spec_problem(spec) or (colour_range_problem(spec) if is_hsl(name) else None)
    if problem:
        raise GenomeError(f"gene {name}: {problem}", path)
    if not values_agree(value, code, spec):
        raise GenomeError(
            f"gene {name}: value {value:g} disagrees with code {code} "
            f"(which decodes to {format_value(spec.minimum + code * spec.step)})", path)
    return spec, code


def _parse_origin(element: ET.Element | None, path: Path) -> Origin:
    if element is None:
        return Origin("manual")
    kind = _attr(element, "kind", path)
    if kind not in ORIGIN_KINDS:
        raise GenomeError(f"origin kind {shown(kind)} is not one of {', '.join(ORIGIN_KINDS)}", path)
    seed_text = element.get("seed")
    seed = None if seed_text is None else _int(seed_text, "origin seed", path)
    parents = tuple(_attr(p, "id", path) for p in element.findall("parent"))
    for parent in parents:
        if ID_PATTERN.fullmatch(parent) is None:
            raise GenomeError(f"parent {shown(parent)} is not a genome id", path)
    operations = tuple(
        Operation(_attr(op, "name", path), tuple((k, v) for k, v in op.attrib.items() if k != "name"))
        for op in element.findall("operation"))
    source_run, source_file = element.get("run"), element.get("file")
    _check_branch(kind, parents, source_run, source_file, path)
    return Origin(kind, seed, parents, operations, source_run, source_file)


def _check_branch(kind: str, parents: tuple[str, ...], source_run: str | None,
                  source_file: str | None, path: Path) -> None:
    """GenomeError unless a branch names one parent and one source, and only a branch a source."""
    sources = [name for name, value in (("run", source_run), ("file", source_file)) if value is not None]
    if kind != "branch":
        if sources:
            raise GenomeError(f"origin kind {kind!r} takes no {sources[0]!r} (only a branch does)", path)
        return
    if len(sources) != 1 or len(parents) != 1:
        raise GenomeError("a branch's origin names one parent and either its run or its file", path)
    source = source_run if source_run is not None else source_file
    assert source is not None
    if not source.startswith("/") or any(ord(c) < 32 or ord(c) == 127 for c in source):
        raise GenomeError(f"origin {sources[0]} {shown(source)} is not an absolute path", path)


def _missing_base_genes(parsed: dict[str, tuple[GeneSpec, int]], path: Path) -> NoReturn:
    """GenomeError naming what the paper's 20 genes lack, or a colour given part RGB, part HSL."""
    missing = [g for g in SCALAR_NAMES if g not in parsed]
    for material in COLOURS:
        if colour_space(parsed, material) is not None:
            continue
        rgb, hsl = (colour_genes(material, space) for space in ("rgb", "hsl"))
        if any(g in parsed for g in rgb) and any(g in parsed for g in hsl):
            raise GenomeError(f"colour {material} mixes RGB and HSL genes", path)
        channels = hsl if any(g in parsed for g in hsl) else rgb
        missing += [g for g in channels if g not in parsed]
    raise GenomeError(f"missing gene(s): {', '.join(missing)}", path)


def parse_genome(data: bytes, path: Path) -> Genome:
    """A genome from file bytes; ``path`` names the file and must match its id."""
    try:
        root = SafeET.fromstring(data, forbid_dtd=True)
    except DefusedXmlException as exc:
        raise GenomeError(f"refused: {type(exc).__name__} (no DTDs, entities or external references)", path) from None
    except ET.ParseError as exc:
        raise GenomeError(f"malformed XML: {exc}", path) from None
    if root.tag != "genome":
        raise GenomeError(f"root element is <{root.tag}>, not <genome>", path)
    version_text = _attr(root, "version", path)
    version = _int(version_text, "version", path)
    if version not in KNOWN_VERSIONS:
        known = ", ".join(str(v) for v in KNOWN_VERSIONS)
        hint = "newer than this terravolve reads; upgrade terravolve" if version > max(KNOWN_VERSIONS) else "unknown"
        raise GenomeError(f"genome format version {version} is {hint} (known: {known})", path)
    _check_structure(root, path)
    gid = _attr(root, "id", path)
    if ID_PATTERN.fullmatch(gid) is None:
        raise GenomeError(f"id {shown(gid)} does not match g<4 digits>-<2+ digits>", path)
    if path.stem != gid:
        raise GenomeError(f"id {shown(gid)} does not match the file name {path.name!r}", path)
    generation = _int(_attr(root, "generation", path), "generation", path)
    if generation != parse_genome_id(gid)[0]:
        raise GenomeError(f"generation {generation} disagrees with id {shown(gid)}", path)
    profile = _attr(root, "profile", path)
    genes_element = root.find("genes")
    if genes_element is None:
        raise GenomeError("missing <genes>", path)
    parsed: dict[str, tuple[GeneSpec, int]] = {}
    for element in genes_element.findall("gene"):
        spec, code = _parse_gene(element, version, path)
        if spec.name in parsed:
            raise GenomeError(f"gene {spec.name!r} appears twice", path)
        parsed[spec.name] = (spec, code)
    if base_gene_names(parsed) is None:
        _missing_base_genes(parsed, path)
    origin = _parse_origin(root.find("origin"), path)
    names = canonical_names(parsed)
    specs = tuple(parsed[g][0] for g in names)
    codes = tuple(parsed[g][1] for g in names)
    return Genome(gid, generation, profile, specs, codes, origin)


def read_genome(path: Path, follow: bool = True) -> Genome:
    """Read and check one genome file (with ``follow=False``, not through a symbolic link)."""
    try:
        with atomic.open_regular(path, follow) as handle:  # a FIFO is refused, not waited on
            data = handle.read(MAX_GENOME_BYTES + 1)
    except OSError as exc:
        raise GenomeError(f"cannot read: {exc.strerror}", path) from None
    except InputError as exc:
        raise GenomeError(exc.message, path) from None
    if len(data) > MAX_GENOME_BYTES:
        raise GenomeError(f"larger than {MAX_GENOME_BYTES // 1024} KiB, which no genome needs "
                          "(refused unread)", path)
    return parse_genome(data, path)
