"""A genome's family: its ancestry and its descendants, as a text tree and as an SVG drawing.

Read only from the genomes' recorded origins (genomes/gen-N/<id>.xml): a genome's parents
are its origin's parents, whatever its kind (bred, elite, random, or any kind a later
version adds), except a branch, whose one parent lives in another run (shown, not
followed). Each step down the family records what the origin says was done: the
crossover and its cut (the kind and its cut points, and which genes came whole from the
other parent), the genes a mutation flipped, an immigrant of the diversity guard, and any
other operation by its name and parameters, so that a new lever's origins read too.

The SVG is drawn here, server-side, one row per generation, newest on top; each node is
a thumbnail linked to its picture (the caller says where thumbnails and links point), a
line to each parent, labelled with the crossover's cut and the genes mutated. It uses
presentation attributes only (no style element), so a page's Content-Security-Policy
without inline styles shows it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from html import escape

from terravolve.core.errors import GenomeError, LayoutError
from terravolve.core.paths import Layout, is_genome_id, parse_genome_id
from terravolve.ga.crossover import recorded_swap
from terravolve.ga.diversity import IMMIGRANT
from terravolve.ga.mutation import parse_flips
from terravolve.model.genes import CODE_MAX
from terravolve.model.genome import Genome, Operation
from terravolve.model.genome_xml import read_genome

#: Generations an ancestry or a descent is followed by default (a run has at most some hundreds).
DEFAULT_DEPTH = 1000
ANCESTRY, DESCENDANTS = "ancestry", "descendants"


@dataclass(frozen=True)
class Step:
    """One genome of a family and what its origin records."""

    id: str
    generation: int
    kind: str
    parents: tuple[str, ...]
    #: The parent in another run or file (a branch), shown but not followed.
    outside: str | None
    #: The crossover: its kind and cut text (``per-gene cuts 3,5,…``), None when not crossed.
    crossover: str | None
    #: Genes taken whole from the second parent by the crossover.
    from_second: tuple[str, ...]
    #: Genes a mutation flipped, each once, in gene order.
    mutated: tuple[str, ...]
    #: Other operations (selection aside) by name, ``name k=v …``.
    others: tuple[str, ...]

    @property
    def summary(self) -> str:
        """One line: the origin and what was done."""
        parts = [self.kind]
        if self.outside:
            parts.append(f"from {self.outside}")
        elif self.parents:
            parts.append("of " + " x ".join(self.parents))
        if self.crossover:
            parts.append(f"crossover {self.crossover}")
        if self.mutated:
            parts.append("mutated " + ", ".join(self.mutated))
        parts += list(self.others)
        return "; ".join(parts)


def _crossover_text(operation: Operation) -> str:
    params = dict(operation.params)
    kind = params.get("kind", "?")
    if params.get("applied") == "false":
        return f"{kind} (not applied)"
    if "mix" in params:  # a chosen pair's: each gene whole from B with this probability
        return f"mix {params['mix']} from B"
    for key in ("cuts", "cut", "mask"):
        if key in params:
            return f"{kind} {key} {params[key]}"
    return kind


def describe(genome: Genome) -> Step:
    """What a genome's origin records, for the tree."""
    origin = genome.origin
    names = genome.gene_names
    crossover: str | None = None
    from_second: tuple[str, ...] = ()
    mutated: list[str] = []
    others: list[str] = []
    for operation in origin.operations:
        if operation.name == "crossover":
            crossover = _crossover_text(operation)
            try:
                swap = recorded_swap(operation, genome.evolved_mask())
                from_second = tuple(n for n, m in zip(names, swap.tolist(), strict=True) if m == CODE_MAX)
            except ValueError:
                from_second = ()
        elif operation.name == "mutation":
            try:
                flipped = {names[gene] for gene, _ in parse_flips(operation.param("bits") or "", names)}
            except ValueError:
                flipped = set()
            mutated += [n for n in names if n in flipped and n not in mutated]
            if operation.param("kind") == "sweep":
                others.append(f"sweep of {operation.param('gene')} (code {operation.param('code')})")
            elif operation.param("kind") == "step":
                others.append(f"more like this (strength {operation.param('strength')})")
        elif operation.name == "selection":
            continue
        elif operation.name == IMMIGRANT:
            twin = operation.param("twin")
            others.append(f"immigrant (replaced a near-copy of {twin}, distance {operation.param('distance')})")
        else:
            params = " ".join(f"{k}={v}" for k, v in operation.params)
            others.append(f"{operation.name} {params}".strip())
    outside = origin.branched_from()
    parents = () if outside else tuple(p for p in origin.parents if is_genome_id(p))
    return Step(genome.id, genome.generation, origin.kind, parents, outside, crossover, from_second,
                tuple(mutated), tuple(others))


@dataclass(frozen=True)
class Family:
    """A genome's ancestry or descendants: the steps by id, and the edges child -> parent."""

    root: str
    direction: str
    steps: Mapping[str, Step]
    #: (child, parent) pairs inside the family.
    edges: tuple[tuple[str, str], ...]
    #: Ids named as parents that are not in the run (a deleted or never-written genome).
    missing: tuple[str, ...] = ()

    def rows(self) -> list[tuple[int, list[str]]]:
        """The family by generation, newest first; ids sorted in each."""
        by_generation: dict[int, list[str]] = {}
        for step in self.steps.values():
            by_generation.setdefault(step.generation, []).append(step.id)
        return [(number, sorted(ids)) for number, ids in sorted(by_generation.items(), reverse=True)]

    def children_of(self, gid: str) -> list[str]:
        """In an ancestry, a genome's parents; in descendants, its children (the tree's branches)."""
        if self.direction == ANCESTRY:
            return [parent for child, parent in self.edges if child == gid]
        return sorted(child for child, parent in self.edges if parent == gid)


def _reader(layout: Layout) -> Callable[[str], Genome | None]:
    cache: dict[str, Genome | None] = {}

    def read(gid: str) -> Genome | None:
        if gid not in cache:
            path = layout.genome_file(gid)
            cache[gid] = read_genome(path) if path.is_file() else None
        return cache[gid]
    return read


def _checked_root(layout: Layout, gid: str) -> Genome:
    if not is_genome_id(gid):
        raise GenomeError(f"{gid!r} is not a genome id (g<generation>-<index>, e.g. g0003-07)")
    generation, _ = parse_genome_id(gid)
    path = layout.genome_file(gid)
    if generation not in layout.generations() or not path.is_file():
        raise LayoutError(f"no genome {gid} in this run", path)
    return read_genome(path)


def ancestry(layout: Layout, gid: str, *, depth: int = DEFAULT_DEPTH) -> Family:
    """A genome and its ancestors in the run, followed through every origin's parents.

    Raises:
        GenomeError: ``gid`` is not an id, or a genome file on the way cannot be read.
        LayoutError: no such genome in the run.
    """
    root = _checked_root(layout, gid)
    read = _reader(layout)
    steps: dict[str, Step] = {gid: describe(root)}
    edges: list[tuple[str, str]] = []
    missing: list[str] = []
    frontier = [gid]
    for _ in range(depth):
        following: list[str] = []
        for child in frontier:
            for parent in steps[child].parents:
                genome = read(parent) if parse_genome_id(parent)[0] < steps[child].generation else None
                if genome is None:
                    if parent not in missing:
                        missing.append(parent)
                    continue
                edges.append((child, parent))
                if parent not in steps:
                    steps[parent] = describe(genome)
                    following.append(parent)
        if not following:
            break
        frontier = following
    return Family(gid, ANCESTRY, steps, tuple(edges), tuple(missing))


def descendants(layout: Layout, gid: str, *, depth: int = DEFAULT_DEPTH) -> Family:
    """A genome and every genome of later generations descending from it.

    Raises:
        As ancestry.
    """
    root = _checked_root(layout, gid)
    steps: dict[str, Step] = {gid: describe(root)}
    edges: list[tuple[str, str]] = []
    frontier = {gid}
    for number in [n for n in layout.generations() if n > root.generation][:depth]:
        found: set[str] = set()
        for path in layout.genome_files(number):
            if not is_genome_id(path.stem):
                continue
            step = describe(read_genome(path))
            linked = [p for p in step.parents if p in frontier]
            if linked:
                steps[step.id] = step
                edges += [(step.id, p) for p in linked]
                found.add(step.id)
        frontier |= found
    return Family(gid, DESCENDANTS, steps, tuple(edges))


# -- as text -------------------------------------------------------------------------------------

def format_tree(family: Family) -> str:
    """The family as an indented tree for a terminal; a genome met again is named, not repeated."""
    lines: list[str] = []
    seen: set[str] = set()

    def walk(gid: str, prefix: str, branch: str, role: str) -> None:
        step = family.steps[gid]
        again = gid in seen
        text = f"{gid}  (seen above)" if again else f"{gid}  {step.summary}"
        lines.append(f"{prefix}{branch}{role}{text}")
        if again:
            return
        seen.add(gid)
        below = family.children_of(gid)
        inner = prefix + ("" if not branch else ("    " if branch.startswith("└") else "│   "))
        for index, other in enumerate(below):
            last = index == len(below) - 1
            mark = ""
            if family.direction == ANCESTRY and len(below) > 1:
                mark = "A: " if index == 0 else "B: "
            walk(other, inner, "└── " if last else "├── ", mark)

    walk(family.root, "", "", "")
    for gid in family.missing:
        lines.append(f"(parent {gid} is not in this run)")
    return "\n".join(lines) + "\n"


def family_dict(family: Family) -> dict[str, object]:
    """A JSON-ready form: every step with its origin's reading, and the edges."""
    return {"root": family.root, "direction": family.direction,
            "genomes": [{"id": s.id, "generation": s.generation, "kind": s.kind, "parents": list(s.parents),
                         "outside": s.outside, "crossover": s.crossover, "from_second": list(s.from_second),
                         "mutated": list(s.mutated), "other": list(s.others)}
                        for s in sorted(family.steps.values(), key=lambda s: s.id)],
            "edges": [list(edge) for edge in family.edges], "missing": list(family.missing)}


# -- as SVG --------------------------------------------------------------------------------------

NODE_W, NODE_H = 96, 72
GAP_X, ROW_H, MARGIN = 28, 150, 16
LABEL_W = 64


def _attrs(**values: object) -> str:
    return " ".join(f'{k.rstrip("_").replace("_", "-")}="{escape(str(v), quote=True)}"' for k, v in values.items())


def lineage_svg(family: Family, *, link: Callable[[str], str], image: Callable[[str], str | None],
                has_picture: Callable[[str], bool] = lambda _: True) -> str:
    """The family as an SVG drawing (one row per generation, newest on top).

    Args:
        family: an ancestry or descendants.
        link: the address a node opens (its picture, or the page of it).
        image: the address of a node's thumbnail, None for none.
        has_picture: whether a genome has a picture (else a grey box).
    """
    rows = family.rows()
    widest = max((len(ids) for _, ids in rows), default=1)
    width = MARGIN * 2 + LABEL_W + widest * NODE_W + (widest - 1) * GAP_X
    height = MARGIN * 2 + len(rows) * ROW_H - (ROW_H - NODE_H - 44)
    where: dict[str, tuple[float, float]] = {}
    for row, (_, unordered) in enumerate(rows):
        ids = _ordered(unordered, family, where)
        span = len(ids) * NODE_W + (len(ids) - 1) * GAP_X
        left = MARGIN + LABEL_W + ((widest * NODE_W + (widest - 1) * GAP_X) - span) / 2
        for index, gid in enumerate(ids):
            where[gid] = (left + index * (NODE_W + GAP_X), MARGIN + row * ROW_H)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
             f'{_attrs(class_="lineage-tree", width=int(width), height=int(height))} '
             f'viewBox="0 0 {int(width)} {int(height)}" role="img" '
             f'aria-label="{escape(family.direction)} of {escape(family.root)}">',
             f"<title>{escape(family.direction.capitalize())} of {escape(family.root)}</title>",
             f'<rect {_attrs(width=int(width), height=int(height), fill="#1d2126")}/>']
    for row, (number, _) in enumerate(rows):
        parts.append(f'<text {_attrs(x=MARGIN, y=MARGIN + row * ROW_H + NODE_H / 2, fill="#8a939c")} '
                     f'font-size="12" font-family="sans-serif">gen {number}</text>')
    parts.append('<g class="edges">')
    for child, parent in family.edges:
        (cx, cy), (px, py) = where[child], where[parent]
        upper, lower = ((cx, cy), (px, py)) if cy < py else ((px, py), (cx, cy))
        x1, y1 = upper[0] + NODE_W / 2, upper[1] + NODE_H + 42
        x2, y2 = lower[0] + NODE_W / 2, lower[1]
        step = family.steps[child]
        second = len(step.parents) > 1 and step.parents[1] == parent
        colour = "#d9a441" if second else "#6fa8dc"
        parts.append(f'<line {_attrs(x1=round(x1, 1), y1=round(y1, 1), x2=round(x2, 1), y2=round(y2, 1), stroke=colour)} '
                     f'stroke-width="2" data-child="{child}" data-parent="{parent}"/>')
    parts.append("</g>")
    for gid, (x, y) in where.items():
        step = family.steps[gid]
        tip = step.summary
        if step.from_second:
            tip += "; whole from the second parent: " + ", ".join(step.from_second)
        parts.append(f'<g class="node" data-id="{gid}" data-kind="{escape(step.kind)}">')
        parts.append(f'<a {_attrs(href=link(gid))}><title>{escape(gid)}: {escape(tip)}</title>')
        thumb = image(gid) if has_picture(gid) else None
        if thumb is not None:
            parts.append(f'<image {_attrs(href=thumb, x=x, y=y, width=NODE_W, height=NODE_H)} '
                         'preserveAspectRatio="xMidYMid slice"/>')
        else:
            parts.append(f'<rect {_attrs(x=x, y=y, width=NODE_W, height=NODE_H, fill="#3a4048")}/>')
        stroke = "#f0f0f0" if gid == family.root else "#59616b"
        parts.append(f'<rect {_attrs(x=x, y=y, width=NODE_W, height=NODE_H, fill="none", stroke=stroke)} '
                     'stroke-width="2"/>')
        parts.append(f'<text {_attrs(x=x, y=y + NODE_H + 13, fill="#e8e8e8")} font-size="11" '
                     f'font-family="sans-serif" font-weight="bold">{escape(gid)}</text>')
        parts.append("</a>")
        for line_no, text in enumerate(_node_notes(step)):
            parts.append(f'<text {_attrs(x=x, y=y + NODE_H + 25 + 11 * line_no, fill="#aab3bc")} '
                         f'font-size="9" font-family="sans-serif">{escape(text)}</text>')
        parts.append("</g>")
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def _ordered(ids: list[str], family: Family, placed: Mapping[str, tuple[float, float]]) -> list[str]:
    """A row's ids ordered by the mean place of their relatives in the rows above (fewer crossings)."""
    def key(gid: str) -> tuple[float, str]:
        xs = [placed[other][0] for edge in family.edges for other in edge if gid in edge and other != gid
              and other in placed]
        return (sum(xs) / len(xs) if xs else 0.0, gid)
    return sorted(ids, key=key)


def _short(items: Iterable[str], room: int) -> str:
    text = ",".join(items)
    return text if len(text) <= room else text[:room - 1] + "…"


def _node_notes(step: Step) -> list[str]:
    """Up to two short lines under a node: the origin and cut, the mutated genes."""
    first = step.kind
    if step.crossover:
        first = "x " + _short([step.crossover.removeprefix("per-gene ")], 17)
    elif step.others:
        first = _short([step.others[0]], 17)
    second = ("mut " + _short(step.mutated, 13)) if step.mutated else ""
    return [first, second] if second else [first]
