"""The Jinja2 environments of the shipped templates (templates/): one factory, strict everywhere.

POV-Ray scenes (render.scene) and HTML pages (the gallery, the studio's pages)
are filled by environments made here, each with StrictUndefined: a name a
template uses that its caller did not give is an error, never an empty string
in a scene or a page. Pages are escaped and their block tags trimmed; scenes
are text as written. A template is compiled once per machine, not once per command: the
compiled code is kept in core.paths.template_cache_dir (Jinja2 checks it against the
template's source), and without it, once per process.
"""

from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING

from terravolve.core.paths import template_cache_dir, templates_dir

if TYPE_CHECKING:
    import jinja2


def _bytecode_cache() -> jinja2.BytecodeCache | None:
    """The compiled templates' folder, or None where it cannot be made (a read-only home)."""
    import jinja2

    class KeptBytecode(jinja2.FileSystemBytecodeCache):
        def dump_bytecode(self, bucket: jinja2.bccache.Bucket) -> None:
            try:
                super().dump_bytecode(bucket)
            except OSError:
                pass  # not kept: compiled again by the next command

    folder = template_cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    except OSError:
        return None
    return KeptBytecode(str(folder))


@cache
def template_environment(*, html: bool, keep_trailing_newline: bool = True) -> jinja2.Environment:
    """The environment of templates/ for HTML pages (``html``: escaped, block tags trimmed) or for
    POV-Ray scenes; ``keep_trailing_newline`` as Jinja2's. One per kind, shared: the loader sees
    a template changed on disk."""
    import jinja2  # only the commands that fill a template pay for it

    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        autoescape=html,
        trim_blocks=html,
        lstrip_blocks=html,
        keep_trailing_newline=keep_trailing_newline,
        bytecode_cache=_bytecode_cache(),
    )
