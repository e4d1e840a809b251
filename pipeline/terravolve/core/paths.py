"""The one owner of the folder layout: generation numbers, ids and file names.

A run folder (``--root``, or found from the current folder as git finds its
repository) holds::

    genomes/run.toml              the run's settings (profile, seed, population)
    genomes/gen-NNNN/<id>.xml     one genome per file
    renders/gen-NNNN/<id>.png     its picture: a person ranks by renaming or tagging these
    renders/gen-NNNN/*.tsv        the tables a person reads: renders, scores, ranking
    renders/gen-NNNN/.work/       hidden: scenes (.pov), POV-Ray logs (.log), cache keys (.key),
                                  POV-Ray's settings and private output folders, shard
                                  manifests and Slurm files; the studio's thumbnails (thumbs/)
    renders/report/               fitness plot, contact sheets, gallery page
    renders/keep.txt              the person's favourites: ids, one a line (``terravolve keep``)
    exports/<id>-WxH-<quality>.png  chosen genomes rendered large (``terravolve export``)
    exports/<id>-WxH-heightmap.png  a genome's height map (16-bit grey), with its .json sidecar,
                                    .pgw world file and, when asked, .tif (float32) and .r16 copies
    exports/<id>-WxH-<quality>-flyover-Ss-Ffps.mp4  a fly-over, its frames in the folder of that name
    exports/.work/                hidden: their scenes, logs, cache keys and POV-Ray's settings
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

from terravolve.core.errors import GenomeError, LayoutError

GALLERY_TEMPLATE = "gallery.html.j2"
#: The studio's pages (Jinja2) and its two static files, in templates/ beside the gallery.
STUDIO_TEMPLATES = {"generation": "studio-generation.html.j2", "genome": "studio-genome.html.j2",
                    "compare": "studio-compare.html.j2", "keepers": "studio-keepers.html.j2",
                    "lineage": "studio-lineage.html.j2", "sweep": "studio-sweep.html.j2"}
STUDIO_STATIC = {"studio.js": "text/javascript", "studio.css": "text/css", "steering.js": "text/javascript"}
PROFILE_SUFFIX = ".toml"


@cache
def _shipped(package: str) -> Path:
    folder = resources.files(package)
    if not isinstance(folder, Path):  # pragma: no cover - a zipped install
        raise LayoutError(f"{package} is not installed as plain files; reinstall Terravolve with pip")
    return folder


def templates_dir() -> Path:
    """The shipped Jinja2 templates (scene and gallery): ``templates/`` of a checkout."""
    return _shipped("terravolve.templates")


def user_cache_dir() -> Path:
    """What Terravolve remembers about this machine between commands (POV-Ray's version, by its
    binary's stat): ``$XDG_CACHE_HOME/terravolve``, else ``~/.cache/terravolve``."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "terravolve"


def povray_version_file() -> Path:
    """POV-Ray's version line as last asked, with the stat of the binary that said it (JSON)."""
    return user_cache_dir() / "povray-version.json"


def template_cache_dir() -> Path:
    """The shipped templates compiled, so a command does not compile them again (Jinja2's
    bytecode cache: it checks each template's source)."""
    return user_cache_dir() / "templates"


def shipped_profiles_dir() -> Path:
    """The shipped profiles: ``genomes/profiles/`` of a checkout."""
    return _shipped("terravolve.profiles")

#: A genome id, ``g0003-07``: the generation (4 digits) and the index in it (2 or more). The one
#: pattern of an id; others that find an id inside a longer name are built from it.
ID_TEXT = r"g(?P<generation>[0-9]{4})-(?P<index>[0-9]{2,})"
ID_PATTERN = re.compile(ID_TEXT)
GENERATION_PATTERN = re.compile(r"gen-(?P<generation>[0-9]{4})")
GENOME_SUFFIX = ".xml"
PICTURE_SUFFIX = ".png"
#: A picture renamed by a person to rank it: ``1-g0003-07.png``, ``2_g0003-01.png``, ``3.g0003-11.png``.
RANKED_PICTURE = re.compile(r"(?P<rank>[0-9]+)[-_.](?P<id>.+)\.png")
MAX_GENERATION = 9999
#: Hidden folder in renders/gen-NNNN/ with what a person does not read: scenes, logs, keys.
WORK_DIR = ".work"
SCENE_SUFFIX = ".pov"
LOG_SUFFIX = ".log"
KEY_SUFFIX = ".key"
#: What a picture's scene was made of, beside its key (render/inputs.py).
INPUTS_SUFFIX = ".inputs"
#: A picture's stand-in while it renders (renders/gen-N/<id>.preview.png), and its work folder.
PREVIEW_SUFFIX = ".preview.png"
PREVIEW_DIR = "preview"
#: Where a generation's slope maps (the per-genome bounds of the terrain's search) live in .work/.
SLOPES_DIR = "slopes"
#: The studio's small copies of a generation's pictures, named by id and the picture's version.
THUMBNAIL_DIR = "thumbs"
THUMBNAIL_SUFFIX = ".jpg"
PICTURE_VERSION = re.compile(r"[0-9a-f]{1,32}-[0-9a-f]{1,16}")
#: The studio's contact sheet of 16 of a generation's pictures: ``sheet-<block>.<version>.jpg``.
SHEET_VERSION = re.compile(r"[0-9a-f]{16}")
#: An exported picture: ``g0003-07-1920x1080-final.png`` (id, size, quality).
EXPORT_PICTURE = re.compile(rf"(?P<id>{ID_TEXT})-(?P<width>[0-9]+)x(?P<height>[0-9]+)-(?P<quality>[a-z]+)\.png")
#: A height map is named as an export of this "quality": ``g0003-07-1920x1080-heightmap.png``.
HEIGHTMAP = "heightmap"
SIDECAR_SUFFIX = ".json"
#: A height map's world file (GDAL and QGIS read it beside a PNG), GeoTIFF and raw 16-bit copies.
WORLD_FILE_SUFFIX = ".pgw"
GEOTIFF_SUFFIX = ".tif"
RAW16_SUFFIX = ".r16"
MOVIE_SUFFIX = ".mp4"
#: A fly-over's name (Layout.flyover_stem): ``g0003-07-480x270-final-flyover-4s-24fps.mp4``.
FLYOVER_MOVIE = re.compile(rf"(?P<id>{ID_TEXT})-(?P<width>[0-9]+)x(?P<height>[0-9]+)-(?P<quality>[a-z]+)"
                           r"-flyover-(?P<seconds>[0-9.e+-]+)s-(?P<fps>[0-9.e+-]+)fps\.mp4")
#: What a height probe is named after: ``path``, ``trace``.
PROBE_NAME = re.compile(r"[a-z0-9]+")
#: The file that marks a run folder (found from any folder inside it).
SETTINGS_FILE = "run.toml"


#: What POV-Ray writes: linear, high-dynamic-range light, tone-mapped into the picture.
RENDER_SUFFIX = ".hdr"


def rendered_light(folder: Path, picture: Path) -> Path:
    """Where POV-Ray writes a picture's light, in its private output folder, until it is complete."""
    return folder / f"{picture.stem}{RENDER_SUFFIX}"


def rendered_data(folder: Path, output: Path) -> Path:
    """Where POV-Ray writes a 16-bit PNG of data (a height map), in its private output folder."""
    return folder / f"{output.stem}{PICTURE_SUFFIX}"


#: POV-Ray writes a picture into a private folder in the scene's folder until it is complete,
#: named after the process that renders it, so that one left by a killed process can be removed.
PRIVATE_OUTPUT = re.compile(r"\.(?P<id>[^/]+)\.out-(?P<host>[A-Za-z0-9-]+)-(?P<pid>[0-9]+)-[^/]+")


def private_output_prefix(gid: str, host: str, pid: int) -> str:
    """The start of a private output folder's name (a random part follows): ``.<id>.out-<host>-<pid>-``."""
    return f".{gid}.out-{host}-{pid}-"


def private_outputs(folder: Path, gid: str = "*") -> list[Path]:
    """The private output folders of a genome (or of all) in a scene folder."""
    return sorted(p for p in folder.glob(f".{gid}.out-*") if PRIVATE_OUTPUT.fullmatch(p.name))


#: What a batch's private output folder is named after, in place of a genome id: one POV-Ray
#: renders several pictures there as the frames of one animation (terravolve.render.batch).
BATCH_LABEL = "batch"



def output_path(path: Path) -> Path:
    """``path`` absolute, its folder resolved but not the file itself: a link at the name is
    replaced by what is written there, never followed to its target."""
    return Path(os.path.realpath(path.parent)) / path.name


@dataclass(frozen=True)
class BatchFiles:
    """A batch's files in its private output folder: the animation's scene, POV-Ray's log, and
    the frames POV-Ray writes (``frame.hdr`` asked for, ``frame1.hdr``, … written)."""

    folder: Path

    @property
    def scene(self) -> Path:
        return self.folder / "batch.pov"

    @property
    def log(self) -> Path:
        return self.folder / "batch.log"

    @property
    def output(self) -> Path:
        """The output file POV-Ray is given; it numbers each frame's file after it."""
        return self.folder / f"frame{RENDER_SUFFIX}"

    def frame(self, number: int, frames: int) -> Path:
        """Where POV-Ray writes frame ``number`` (from 1) of ``frames``: the number padded to the
        width of the last one (``frame07.hdr`` of 12)."""
        return self.folder / f"frame{number:0{len(str(frames))}d}{RENDER_SUFFIX}"


def genome_id(generation: int, index: int) -> str:
    """The id of the ``index``-th genome of a generation, e.g. ``g0003-07``."""
    if not 0 <= generation <= MAX_GENERATION or index < 0:
        raise ValueError(f"no id for generation {generation}, index {index}")
    return f"g{generation:04d}-{index:02d}"


def _not_an_id(text: str) -> GenomeError:
    return GenomeError(f"{text!r} is not a genome id (like g0003-07)")


def parse_genome_id(text: str) -> tuple[int, int]:
    """(generation, index) of an id; GenomeError when it is not an id."""
    match = ID_PATTERN.fullmatch(text)
    if match is None:
        raise _not_an_id(text)
    return int(match["generation"]), int(match["index"])


def is_genome_id(text: str) -> bool:
    return ID_PATTERN.fullmatch(text) is not None


def parse_ranked_picture(name: str) -> tuple[int, str] | None:
    """(rank, id text) of a rank-prefixed picture name, or None if it has no prefix."""
    match = RANKED_PICTURE.fullmatch(name)
    if match is None or is_genome_id(name[:-4]):
        return None
    return int(match["rank"]), match["id"]


def parse_preview_name(name: str) -> tuple[int | None, str] | None:
    """(rank or None, id) of a preview's file name: ``g0003-07.preview.png``, or rank-prefixed as a
    person renamed it (``1-g0003-07.preview.png``); None for any other name."""
    if not name.endswith(PREVIEW_SUFFIX):
        return None
    stem = name[:-len(PREVIEW_SUFFIX)]
    if is_genome_id(stem):
        return None, stem
    ranked = parse_ranked_picture(stem + PICTURE_SUFFIX)
    return ranked if ranked is not None and is_genome_id(ranked[1]) else None


def id_of_picture_name(text: str) -> str | None:
    """The genome id a command-line argument names: an id, or a picture's file name or path,
    plain or rank-prefixed (``g0003-07``, ``g0003-07.png``, ``1-g0003-07.png``, ``1-g0003-07``);
    None when it names none."""
    name = text.rsplit("/", 1)[-1]
    stem = name[:-len(PICTURE_SUFFIX)] if name.endswith(PICTURE_SUFFIX) else name
    if is_genome_id(stem):
        return stem
    ranked = parse_ranked_picture(stem + PICTURE_SUFFIX)
    return ranked[1] if ranked is not None and is_genome_id(ranked[1]) else None


def genome_id_of(text: str) -> str:
    """The genome id a command-line argument names, as id_of_picture_name reads it.

    Raises:
        GenomeError: it names none (``'x' is not a genome id (like g0003-07)``, exit 3).
    """
    gid = id_of_picture_name(text)
    if gid is None:
        raise _not_an_id(text)
    return gid


def id_lines(text: str) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """The entries of an id list (``keep.txt``, ``ranking.txt``): one genome id a line, ``#``
    starts a comment, blank lines skipped. Returns (line number, id) of every id in order, and
    (line number, text) of every entry that is not an id."""
    ids: list[tuple[int, str]] = []
    bad: list[tuple[int, str]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        entry = line.split("#", 1)[0].strip()
        if entry:
            (ids if is_genome_id(entry) else bad).append((number, entry))
    return ids, bad


def format_id_lines(header: str, ids: Iterable[str]) -> str:
    """The text of an id list: ``header`` (comment lines, each ending in a newline), one id a line."""
    return header + "".join(f"{gid}\n" for gid in ids)


def genome_file_in(folder: Path, gid: str) -> Path:
    """Where a genome is written in any folder: ``<folder>/<id>.xml``."""
    return folder / f"{gid}{GENOME_SUFFIX}"


def genome_files_in(folder: Path) -> list[Path]:
    """The genome files of a folder, sorted (none when it is no folder)."""
    return sorted(folder.glob(f"*{GENOME_SUFFIX}")) if folder.is_dir() else []


def profile_file_in(folder: Path, name: str) -> Path:
    """A profile by name in a folder of profiles."""
    return folder / f"{name}{PROFILE_SUFFIX}"


def profile_files_in(folder: Path) -> list[Path]:
    return sorted(folder.glob(f"*{PROFILE_SUFFIX}"))


@dataclass(frozen=True)
class PovraySettings:
    """POV-Ray's files in a settings folder: its ini, and a private HOME holding its conf."""

    folder: Path

    @property
    def ini(self) -> Path:
        return self.folder / "render.ini"

    @property
    def home(self) -> Path:
        return self.folder / "home"

    @property
    def conf(self) -> Path:
        """Where POV-Ray 3.7 reads its I/O-restriction conf: ``$HOME/.povray/3.7/povray.conf``."""
        return self.home / ".povray" / "3.7" / "povray.conf"


def generation_name(generation: int) -> str:
    return f"gen-{generation:04d}"


def parse_generation(text: str) -> int:
    """A generation number from ``3``, ``0003`` or ``gen-0003``."""
    match = GENERATION_PATTERN.fullmatch(text)
    digits = match["generation"] if match else text
    if not digits.isdigit() or int(digits) > MAX_GENERATION:
        raise LayoutError(f"{text!r} is not a generation (a number, or gen-NNNN)")
    return int(digits)


def find_run(start: Path) -> Path:
    """The run folder ``start`` is in, as git finds its repository: the nearest of ``start``
    and its parents that holds ``genomes/run.toml``; ``start`` itself when none does."""
    start = start.absolute()
    for folder in (start, *start.parents):
        if (folder / "genomes" / SETTINGS_FILE).is_file():
            return folder
    return start


@dataclass(frozen=True)
class Layout:
    """Paths of one run folder."""

    root: Path

    @property
    def genomes_dir(self) -> Path:
        return self.root / "genomes"

    @property
    def renders_dir(self) -> Path:
        return self.root / "renders"

    @property
    def settings_file(self) -> Path:
        return self.genomes_dir / SETTINGS_FILE

    def generation_dir(self, generation: int) -> Path:
        return self.genomes_dir / generation_name(generation)

    def render_dir(self, generation: int) -> Path:
        return self.renders_dir / generation_name(generation)

    def genome_file(self, gid: str) -> Path:
        generation, _ = parse_genome_id(gid)
        return genome_file_in(self.generation_dir(generation), gid)

    @property
    def locks_file(self) -> Path:
        """The genes the person locked (``terravolve lock``): copied unchanged by every breeding."""
        return self.genomes_dir / "locks.toml"

    @property
    def profiles_dir(self) -> Path:
        """The run's own profiles, found before the shipped ones."""
        return self.genomes_dir / "profiles"

    def picture_file(self, gid: str) -> Path:
        """A genome's picture under its plain name (``pictures_by_id`` also finds renamed ones)."""
        generation, _ = parse_genome_id(gid)
        return self.render_dir(generation) / f"{gid}{PICTURE_SUFFIX}"

    def work_dir(self, generation: int) -> Path:
        """The hidden folder of a generation's scenes, logs, cache keys and cluster files."""
        return self.render_dir(generation) / WORK_DIR

    def _work_file(self, gid: str, suffix: str) -> Path:
        generation, _ = parse_genome_id(gid)
        return self.work_dir(generation) / f"{gid}{suffix}"

    def scene_file(self, gid: str) -> Path:
        """The POV-Ray scene of a genome."""
        return self._work_file(gid, SCENE_SUFFIX)

    def log_file(self, gid: str) -> Path:
        """POV-Ray's output for a genome's render."""
        return self._work_file(gid, LOG_SUFFIX)

    def key_file(self, gid: str) -> Path:
        """The cache key of a genome's picture: what it was rendered from."""
        return self._work_file(gid, KEY_SUFFIX)

    def inputs_file(self, gid: str) -> Path:
        """What a genome's picture's scene was made of, with its key: an unchanged genome is
        told up to date without its scene (render/inputs.py)."""
        return self._work_file(gid, INPUTS_SUFFIX)

    def preview_file(self, gid: str) -> Path:
        """A genome's preview while its picture renders: ``<id>.preview.png``, a fifth-size draft."""
        generation, _ = parse_genome_id(gid)
        return self.render_dir(generation) / f"{gid}{PREVIEW_SUFFIX}"

    def preview_files(self, generation: int) -> dict[Path, tuple[int | None, str]]:
        """The previews in a generation's folder, each with its (rank or None, id): plain, or
        renamed with a rank as a person ranks a picture (``1-g0003-07.preview.png``)."""
        folder = self.render_dir(generation)
        if not folder.is_dir():
            return {}
        return {path: parsed for path in sorted(folder.glob(f"*{PREVIEW_SUFFIX}"))
                if not path.name.startswith(".") and (parsed := parse_preview_name(path.name)) is not None}

    def preview_work_file(self, gid: str, suffix: str) -> Path:
        """A preview's log or cache key: in ``.work/preview/``, apart from the pictures' own."""
        generation, _ = parse_genome_id(gid)
        return self.work_dir(generation) / PREVIEW_DIR / f"{gid}{suffix}"

    def slopes_file(self, key: str) -> Path:
        """A terrain's measured slopes by their key (render/slopes.py): ``renders/.slopes/<key>.json``,
        one per terrain of the run, so an elite or a twin reads its genome's, whatever its id."""
        if not re.fullmatch(r"[0-9a-f]{64}", key):
            raise ValueError(f"no slopes file for the key {key!r}")
        return self.renders_dir / f".{SLOPES_DIR}" / f"{key}{SIDECAR_SUFFIX}"

    def slopes_work_file(self, gid: str, suffix: str) -> Path:
        """A slope map's scene, log, key, map or measured slopes: in ``.work/slopes/``, apart from the pictures' own."""
        generation, _ = parse_genome_id(gid)
        return self.work_dir(generation) / SLOPES_DIR / f"{gid}{suffix}"

    def key_files(self) -> list[Path]:
        """Every cache key of the run, so a picture rendered once is copied, not rendered again."""
        return sorted(self.renders_dir.glob(f"gen-[0-9][0-9][0-9][0-9]/{WORK_DIR}/*{KEY_SUFFIX}"))

    def povray_dir(self, generation: int) -> Path:
        """POV-Ray's settings for a generation's renders: its ini and I/O-restriction conf."""
        return self.work_dir(generation) / "povray"

    def thumbnails_dir(self, generation: int) -> Path:
        """The studio's thumbnails of a generation's pictures (made once, remade when a picture changes)."""
        return self.work_dir(generation) / THUMBNAIL_DIR

    def thumbnail_file(self, gid: str, version: str) -> Path:
        """The thumbnail of version ``version`` (``<mtime>-<size>`` in hex) of a genome's picture."""
        if not PICTURE_VERSION.fullmatch(version):
            raise ValueError(f"{version!r} is not a picture version")
        generation, _ = parse_genome_id(gid)
        return self.thumbnails_dir(generation) / f"{gid}.{version}{THUMBNAIL_SUFFIX}"

    def thumbnail_files(self, gid: str) -> list[Path]:
        """Every thumbnail of a genome's picture, of any version."""
        generation, _ = parse_genome_id(gid)
        folder = self.thumbnails_dir(generation)
        return sorted(folder.glob(f"{gid}.*{THUMBNAIL_SUFFIX}")) if folder.is_dir() else []

    def sheet_file(self, generation: int, block: int, version: str) -> Path:
        """The studio's sheet of thumbnails ``block`` (pictures 16*block ...) of a generation, at ``version``."""
        if not SHEET_VERSION.fullmatch(version) or block < 0:
            raise ValueError(f"{block!r}, {version!r} do not name a sheet")
        return self.thumbnails_dir(generation) / f"sheet-{block}.{version}{THUMBNAIL_SUFFIX}"

    def sheet_files(self, generation: int, block: int) -> list[Path]:
        """Every version of a generation's sheet ``block``."""
        folder = self.thumbnails_dir(generation)
        return sorted(folder.glob(f"sheet-{block}.*{THUMBNAIL_SUFFIX}")) if folder.is_dir() else []

    def scores_file(self, generation: int) -> Path:
        return self.render_dir(generation) / "scores.tsv"

    def scores_cache_file(self, generation: int) -> Path:
        """Raw measure values by picture content hash, so unchanged pictures are not re-measured."""
        return self.work_dir(generation) / "scores-cache.json"

    def diversity_cache_file(self, generation: int) -> Path:
        """The generation's picture diversity with the pictures' versions it was measured on, so
        ``history`` and the report read no picture that has not changed."""
        return self.work_dir(generation) / "diversity.json"

    def person_ranking_file(self, generation: int) -> Path:
        """The person's plain-text ranking: ids best first."""
        return self.render_dir(generation) / "ranking.txt"

    def all_pictures(self, generation: int) -> list[Path]:
        """Every picture in a generation's render folder, renamed or not (none if no folder).

        Hidden names are not pictures: they are files being written (atomic.replacing's
        temporary ``.g0003-07.png.tmp-….png``), or left by a process killed while writing.
        """
        folder = self.render_dir(generation)
        if not folder.is_dir():
            return []
        return sorted(p for p in folder.glob(f"*{PICTURE_SUFFIX}")
                      if not p.name.startswith(".") and not p.name.endswith(PREVIEW_SUFFIX) and p.is_file())

    def genome_ids(self, generation: int) -> list[str]:
        """The ids of a generation's genome files, sorted (other .xml names are not genomes)."""
        return [p.stem for p in self.genome_files(generation) if is_genome_id(p.stem)]

    def bred_ranking_file(self, generation: int) -> Path:
        """The effective ranking a generation was bred from, and who decided it."""
        return self.render_dir(generation) / "ranking.tsv"

    def render_manifest(self, generation: int) -> Path:
        """What the render stage did per picture: id, status (rendered/cached/copied/failed), seconds."""
        return self.render_dir(generation) / "renders.tsv"

    def shard_manifest(self, generation: int, index: int, count: int) -> Path:
        """What shard ``index`` of ``count`` (1-based) did: id, status, seconds, attempts."""
        return self.work_dir(generation) / f"shard-{index:02d}-of-{count:02d}.tsv"

    def shard_manifests(self, generation: int, count: int) -> list[Path]:
        """The manifests the shards of a ``count``-way split have written so far."""
        folder = self.work_dir(generation)
        return sorted(folder.glob(f"shard-[0-9][0-9]*-of-{count:02d}.tsv")) if folder.is_dir() else []

    def slurm_script(self, generation: int) -> Path:
        """The job-array script ``terravolve cluster slurm`` writes for a generation by default."""
        return self.work_dir(generation) / "render-array.sbatch"

    def slurm_log_pattern(self, generation: int) -> Path:
        """Where Slurm writes each array task's output (%A job id, %a task id)."""
        return self.work_dir(generation) / "slurm-%A_%a.out"

    @property
    def keep_file(self) -> Path:
        """The person's favourites: genome ids, one a line (``terravolve keep``)."""
        return self.renders_dir / "keep.txt"

    @property
    def exports_dir(self) -> Path:
        """Chosen genomes rendered at any size and quality (``terravolve export``)."""
        return self.root / "exports"

    @property
    def export_work_dir(self) -> Path:
        """The hidden folder of the exports' scenes, logs and cache keys."""
        return self.exports_dir / WORK_DIR

    @property
    def export_povray_dir(self) -> Path:
        """POV-Ray's settings for the exports' renders."""
        return self.export_work_dir / "povray"

    @staticmethod
    def export_stem(gid: str, size: tuple[int, int], quality: str) -> str:
        """An export's name without suffix: ``g0003-07-1920x1080-final``."""
        parse_genome_id(gid)
        if not quality.isalpha() or not quality.islower():
            raise ValueError(f"no export name for quality {quality!r}")
        return f"{gid}-{size[0]}x{size[1]}-{quality}"

    def export_file(self, gid: str, size: tuple[int, int], quality: str) -> Path:
        """An exported picture: ``exports/g0003-07-1920x1080-final.png``."""
        return self.exports_dir / f"{self.export_stem(gid, size, quality)}{PICTURE_SUFFIX}"

    def _export_work_file(self, gid: str, size: tuple[int, int], quality: str, suffix: str) -> Path:
        return self.export_work_dir / f"{self.export_stem(gid, size, quality)}{suffix}"

    def export_scene_file(self, gid: str, size: tuple[int, int], quality: str) -> Path:
        return self._export_work_file(gid, size, quality, SCENE_SUFFIX)

    def export_log_file(self, gid: str, size: tuple[int, int], quality: str) -> Path:
        return self._export_work_file(gid, size, quality, LOG_SUFFIX)

    def export_key_file(self, gid: str, size: tuple[int, int], quality: str) -> Path:
        """The cache key of an export: what it was rendered from."""
        return self._export_work_file(gid, size, quality, KEY_SUFFIX)

    def export_band_stem(self, gid: str, size: tuple[int, int], quality: str, index: int, count: int) -> str:
        """One band of rows of an export rendered in parts: ``g0003-07-1920x1080-final.band-1-of-2``."""
        if not 1 <= index <= count:
            raise ValueError(f"no band {index} of {count}")
        return f"{self.export_stem(gid, size, quality)}.band-{index}-of-{count}"

    def export_band_files(self, gid: str, size: tuple[int, int], quality: str, index: int, count: int
                          ) -> tuple[Path, Path, Path]:
        """A band's light (POV-Ray's HDR), log and cache key, in ``exports/.work/``."""
        stem = self.export_band_stem(gid, size, quality, index, count)
        return tuple(self.export_work_dir / f"{stem}{suffix}"  # type: ignore[return-value]
                     for suffix in (RENDER_SUFFIX, LOG_SUFFIX, KEY_SUFFIX))

    def heightmap_file(self, gid: str, size: tuple[int, int]) -> Path:
        """A height map: ``exports/g0003-07-1920x1080-heightmap.png`` (16-bit grey)."""
        return self.export_file(gid, size, HEIGHTMAP)

    def heightmap_sidecar(self, gid: str, size: tuple[int, int]) -> Path:
        """What a height map's grey means: ``exports/g0003-07-1920x1080-heightmap.json``."""
        return self.exports_dir / f"{self.export_stem(gid, size, HEIGHTMAP)}{SIDECAR_SUFFIX}"

    def heightmap_world_file(self, gid: str, size: tuple[int, int]) -> Path:
        """Where the height map lies, for GIS tools: ``exports/g0003-07-1920x1080-heightmap.pgw``."""
        return self.exports_dir / f"{self.export_stem(gid, size, HEIGHTMAP)}{WORLD_FILE_SUFFIX}"

    def heightmap_geotiff(self, gid: str, size: tuple[int, int]) -> Path:
        """The heights in metres, float32: ``exports/g0003-07-1920x1080-heightmap.tif`` (a GeoTIFF)."""
        return self.exports_dir / f"{self.export_stem(gid, size, HEIGHTMAP)}{GEOTIFF_SUFFIX}"

    def heightmap_raw(self, gid: str, size: tuple[int, int]) -> Path:
        """The PNG's greys as raw 16-bit little-endian: ``exports/g0003-07-1920x1080-heightmap.r16``."""
        return self.exports_dir / f"{self.export_stem(gid, size, HEIGHTMAP)}{RAW16_SUFFIX}"

    def heightmap_work_file(self, gid: str, size: tuple[int, int], suffix: str) -> Path:
        """A height map's scene, log or key (``suffix``) in ``exports/.work/``."""
        return self._export_work_file(gid, size, HEIGHTMAP, suffix)

    def probe_work_file(self, gid: str, name: str, suffix: str) -> Path:
        """A height probe's scene, log, key or 1-pixel picture: ``exports/.work/<id>-probe-<name><suffix>``."""
        parse_genome_id(gid)
        if not PROBE_NAME.fullmatch(name):
            raise ValueError(f"no probe file for {name!r}")
        return self.export_work_dir / f"{gid}-probe-{name}{suffix}"

    @staticmethod
    def flyover_stem(gid: str, size: tuple[int, int], quality: str, seconds: float, fps: float) -> str:
        """A fly-over's name without suffix: ``g0003-07-480x270-final-flyover-4s-24fps``."""
        if not (seconds > 0 and fps > 0):
            raise ValueError(f"no fly-over name for {seconds!r} s at {fps!r} fps")
        return f"{Layout.export_stem(gid, size, quality)}-flyover-{seconds:g}s-{fps:g}fps"

    def flyover_file(self, gid: str, size: tuple[int, int], quality: str, seconds: float, fps: float) -> Path:
        """A fly-over: ``exports/g0003-07-480x270-final-flyover-4s-24fps.mp4``."""
        return self.exports_dir / f"{self.flyover_stem(gid, size, quality, seconds, fps)}{MOVIE_SUFFIX}"

    def flyover_frames_dir(self, gid: str, size: tuple[int, int], quality: str, seconds: float,
                           fps: float) -> Path:
        """A fly-over's frames: ``exports/g0003-07-480x270-final-flyover-4s-24fps/``."""
        return self.exports_dir / self.flyover_stem(gid, size, quality, seconds, fps)

    def flyover_frame(self, gid: str, size: tuple[int, int], quality: str, seconds: float, fps: float,
                      index: int) -> Path:
        """One frame of a fly-over: ``…-flyover-4s-24fps/frame-0000.png``."""
        return self.flyover_frames_dir(gid, size, quality, seconds, fps) / f"frame-{index:04d}{PICTURE_SUFFIX}"

    def flyover_key_file(self, gid: str, size: tuple[int, int], quality: str, seconds: float, fps: float) -> Path:
        """What a fly-over's MP4 was encoded from (its frames' keys): ``exports/.work/…-flyover-4s-24fps.key``."""
        return self.export_work_dir / f"{self.flyover_stem(gid, size, quality, seconds, fps)}{KEY_SUFFIX}"

    def flyover_work_file(self, gid: str, size: tuple[int, int], quality: str, seconds: float, fps: float,
                          index: int, suffix: str) -> Path:
        """A frame's scene, log or key in ``exports/.work/``: ``…-flyover-4s-24fps-0000.pov``."""
        stem = self.flyover_stem(gid, size, quality, seconds, fps)
        return self.export_work_dir / f"{stem}-{index:04d}{suffix}"

    def export_files(self) -> list[tuple[Path, str, tuple[int, int], str]]:
        """The exported pictures: (path, id, size, quality), sorted by name (none when no folder)."""
        folder = self.exports_dir
        if not folder.is_dir():
            return []
        found = []
        for child in sorted(folder.glob(f"*{PICTURE_SUFFIX}")):
            match = EXPORT_PICTURE.fullmatch(child.name)
            if match is not None and child.is_file():
                found.append((child, match["id"], (int(match["width"]), int(match["height"])),
                              match["quality"]))
        return found

    def flyover_files(self) -> list[tuple[Path, str, tuple[int, int], str]]:
        """The fly-overs' videos: (path, id, size, quality), sorted by name (none when no folder)."""
        folder = self.exports_dir
        if not folder.is_dir():
            return []
        found = []
        for child in sorted(folder.glob(f"*{MOVIE_SUFFIX}")):
            match = FLYOVER_MOVIE.fullmatch(child.name)
            if match is not None and child.is_file():
                found.append((child, match["id"], (int(match["width"]), int(match["height"])),
                              match["quality"]))
        return found

    @property
    def taste_file(self) -> Path:
        """The run's taste model, learned from the generations a person ranked (terravolve.rank.taste)."""
        return self.renders_dir / "taste.json"

    @property
    def autopilot_file(self) -> Path:
        """Where the autopilot (``terravolve evolve``) is going, so a rerun resumes it."""
        return self.renders_dir / "autopilot.toml"

    def autopilot_record(self, generation: int) -> Path:
        """The settings a generation was ranked and bred with by the autopilot."""
        return self.render_dir(generation) / "autopilot.toml"

    @property
    def report_dir(self) -> Path:
        return self.renders_dir / "report"

    @property
    def fitness_plot(self) -> Path:
        """Best, mean and worst of the measures per generation (``terravolve report``)."""
        return self.report_dir / "fitness.png"

    @property
    def agreement_plot(self) -> Path:
        """How far each measure and the taste model agree with the person (``terravolve report``)."""
        return self.report_dir / "agreement.png"

    @property
    def history_table(self) -> Path:
        """The run history the fitness plot is drawn from, as TSV."""
        return self.report_dir / "history.tsv"

    @property
    def gallery_page(self) -> Path:
        return self.report_dir / "index.html"

    @property
    def report_pictures_dir(self) -> Path:
        """The gallery's own names for the pictures: one link per genome id, so renaming a
        picture in a file manager (to rank it) after ``report`` breaks no link of the page."""
        return self.report_dir / "pictures"

    def report_picture(self, gid: str) -> Path:
        return self.report_pictures_dir / f"{gid}{PICTURE_SUFFIX}"

    def contact_sheet(self, generation: int) -> Path:
        """A generation's pictures on one labelled sheet."""
        return self.report_dir / f"{generation_name(generation)}{PICTURE_SUFFIX}"

    def generations(self) -> list[int]:
        """Generation numbers that have a genome folder, ascending."""
        if not self.genomes_dir.is_dir():
            return []
        found = []
        for child in self.genomes_dir.iterdir():
            match = GENERATION_PATTERN.fullmatch(child.name)
            if match and child.is_dir():
                found.append(int(match["generation"]))
        return sorted(found)

    def latest_generation(self) -> int:
        found = self.generations()
        if not found:
            raise LayoutError("no generation yet (run `terravolve init` first)", self.genomes_dir)
        return found[-1]

    def resolve_generation(self, text: str | None) -> int:
        """The generation a command names, or the latest one."""
        return self.latest_generation() if text is None else parse_generation(text)

    def pictures_by_id(self, generation: int) -> dict[str, Path]:
        """Genome id → its picture in renders/gen-N/, under ``<id>.png`` or a rank-prefixed name.

        The plain name wins when both exist; two rank-prefixed names of one id
        are an error (the ranking stage reports the conflict in full).
        """
        folder = self.render_dir(generation)
        plain: dict[str, Path] = {}
        renamed: dict[str, list[Path]] = {}
        if folder.is_dir():
            for child in sorted(folder.glob(f"*{PICTURE_SUFFIX}")):
                if child.name.endswith(PREVIEW_SUFFIX):  # a stand-in, not the picture
                    continue
                if is_genome_id(child.stem):
                    plain[child.stem] = child
                elif (ranked := parse_ranked_picture(child.name)) is not None:
                    renamed.setdefault(ranked[1], []).append(child)
        for gid, paths in renamed.items():
            if gid in plain:
                continue
            if len(paths) > 1:
                raise LayoutError(f"several pictures of {gid}: {', '.join(p.name for p in paths)}",
                                  folder)
            plain[gid] = paths[0]
        return plain

    def genome_files(self, generation: int) -> list[Path]:
        folder = self.generation_dir(generation)
        if not folder.is_dir():
            raise LayoutError(f"generation {generation} does not exist", folder)
        return genome_files_in(folder)
