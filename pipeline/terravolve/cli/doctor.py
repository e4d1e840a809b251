"""The doctor command: what this machine can render with, and what to install."""

from __future__ import annotations

import json

import click

from terravolve.cli.options import json_option


@click.command()
@json_option
def doctor(as_json: bool) -> None:
    """Check POV-Ray, the bubblewrap sandbox, ffmpeg, Dask and Chromium: each with its version,
    a verdict and the fix when it is missing. Exit 0 when a render can run here, else 4 (POV-Ray
    or its sandbox cannot run)."""
    from terravolve.render.doctor import can_render, diagnose

    checks = diagnose()
    ready = can_render(checks)
    if as_json:
        click.echo(json.dumps({"can_render": ready, "checks": [c.to_dict() for c in checks]}, indent=2))
    else:
        for check in checks:
            mark = "ok     " if check.ok else ("MISSING" if check.needed else "missing")
            click.echo(f"{mark}  {check.name:<10}  {check.found}")
            click.echo(f"{'':9}  {'':<10}  for: {check.role}{'' if check.needed else ' (optional)'}")
            if check.fix:
                click.echo(f"{'':9}  {'':<10}  fix: {check.fix}")
        click.echo("a render can run here" if ready else "a render cannot run here: see the fixes above")
    if not ready:
        raise SystemExit(4)


COMMANDS = [doctor]
