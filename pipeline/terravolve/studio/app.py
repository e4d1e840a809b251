"""The studio's web application (Starlette): pages, pictures by id, ranking and breeding by POST.

Every request needs the studio's token, from the URL it printed (``?token=``) or the
cookie the first page sets; a state change is a POST that also carries the token
in the ``X-Studio-Token`` header (a cookie alone changes nothing). Pictures are
addressed by genome id and looked up in the run folder; no path from the client
is ever opened.
"""

from __future__ import annotations

import functools
import secrets
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.datastructures import MutableHeaders
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, PlainTextResponse, Response
from starlette.routing import Route
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from terravolve.core.errors import BusyError, TerravolveError, error_lines
from terravolve.core.paths import (
    MAX_GENERATION,
    MOVIE_SUFFIX,
    STUDIO_STATIC,
    STUDIO_TEMPLATES,
    Layout,
    is_genome_id,
    parse_genome_id,
    templates_dir,
)
from terravolve.core.templates import template_environment
from terravolve.model.genome_xml import read_genome
from terravolve.rank.ranking import Ranking
from terravolve.render.settings import RenderSettings
from terravolve.score.measures import measure_names
from terravolve.studio.cache import FileMemo, Memo, fingerprint
from terravolve.studio.pictures import (
    Sheets,
    Thumbnails,
    bytes_response,
    content_version,
    file_response,
    picture_version,
    servable,
    sheet_version,
)
from terravolve.studio.ranks import RankBook
from terravolve.studio.steps import EXPORT, Breeder, JobState
from terravolve.studio.views import (
    MARK_LABELS,
    agreement_inputs,
    agreement_line,
    compare_page,
    diversity_inputs,
    diversity_line,
    final_page,
    generation_page,
    genome_page,
    keepers_page,
    lineage_page,
    picture_url,
    sweep_page,
)

COOKIE = "terravolve_studio"
TOKEN_HEADER = "X-Studio-Token"
SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self'; object-src 'none'; frame-ancestors 'none'",
    "Referrer-Policy": "no-referrer",
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
}
REFUSED = "403: this studio needs its token; open the address `terravolve studio` printed\n"


#: The names a browser on this machine reaches the studio by; a studio bound to another
#: address (--host) also answers to that address.
LOOPBACK_NAMES = frozenset({"127.0.0.1", "localhost", "::1"})
ANY_ADDRESS = frozenset({"0.0.0.0", "::"})


def host_name(header: str) -> str:
    """The name in a Host header, without its port (``[::1]:8765`` → ``::1``), in lower case."""
    text = header.strip().lower()
    if text.startswith("["):
        return text[1:text.find("]")] if "]" in text else text
    return text.rsplit(":", 1)[0] if text.count(":") == 1 else text


class TokenGuard:
    """Refuses (403) any request without the token; POSTs need it in a header, not only the cookie.

    A plain ASGI middleware (Starlette's BaseHTTPMiddleware costs every request a
    task and a stream): it reads the headers, then passes the request on untouched
    and adds the security headers (and, for a first page, the cookie) to the answer.
    """

    def __init__(self, app: ASGIApp, token: str, hosts: frozenset[str] | None = LOOPBACK_NAMES) -> None:
        self.app = app
        self.token = token.encode()
        self.hosts = hosts
        self.cookie = f"{COOKIE}={token}; HttpOnly; Path=/; SameSite=strict"

    def _allowed(self, request: Request) -> bool:
        if self.hosts is not None and host_name(request.headers.get("host", "")) not in self.hosts:
            return False  # another name for this address (DNS rebinding): refused, token or not
        if request.method == "POST":
            given = request.headers.get(TOKEN_HEADER, "")
        else:
            given = request.query_params.get("token") or request.cookies.get(COOKIE, "")
        return bool(given) and secrets.compare_digest(given.encode(), self.token)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "lifespan":
            await self.app(scope, receive, send)
            return
        if scope["type"] != "http":  # no websockets here
            await send({"type": "websocket.close", "code": 1008})
            return
        request = Request(scope)
        if not self._allowed(request):
            response = PlainTextResponse(REFUSED, 403, headers=SECURITY_HEADERS)
            await response(scope, receive, send)
            return
        set_cookie = "token" in request.query_params

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                headers.update(SECURITY_HEADERS)
                if set_cookie:
                    headers.append("set-cookie", self.cookie)
            await send(message)

        await self.app(scope, receive, send_with_headers)


def _error(exc: TerravolveError, status: int = 409) -> JSONResponse:
    return JSONResponse({"error": error_lines(exc)}, status)


async def _run_problem(request: Request, exc: Exception) -> Response:
    """A run file's problem (two pictures naming one id, a damaged file) as the command line
    tells it, one line a problem, with 409: the run is in a state the studio cannot serve."""
    assert isinstance(exc, TerravolveError)
    return PlainTextResponse("409: " + "\n".join(error_lines(exc)) + "\n", 409)


#: The studio's icon: a ridge under a sun (the browser asks for it on every page).
FAVICON = (b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 16 16"><rect width="16" height="16" '
           b'fill="#8fb6d9"/><circle cx="11.5" cy="4.5" r="2" fill="#fff3c4"/><path d="M0 16 5 7l3 4 2-3 6 '
           b'8z" fill="#5b6b4e"/></svg>')


def _ranking_json(ranking: Ranking) -> dict[str, object]:
    return {"user": {gid: ranking.entry(gid).rank for gid in ranking.person_ranked},
            "ranks": {e.id: e.rank for e in ranking.entries}, "error": []}


async def _json_body(request: Request) -> dict[str, Any]:
    try:
        body = await request.json()
    except ValueError:
        body = None
    return body if isinstance(body, dict) else {}


def create_app(layout: Layout, token: str, render: RenderSettings = RenderSettings(), *,
               host: str | None = None) -> Starlette:
    """The studio for one run folder, guarded by ``token``; breeds and exports with ``render``'s
    settings. It answers to the loopback names, and to ``host`` when it is bound there."""
    environment = template_environment(html=True, keep_trailing_newline=False)
    book = RankBook(layout)
    genomes = FileMemo(read_genome)
    thumbnails = Thumbnails(layout)
    sheets = Sheets(layout)
    breeder = Breeder(layout, render, finished=sheets.prepare, freeze=book.freeze)
    static_files = FileMemo(lambda path: path.read_bytes())
    agreements: Memo[str | None] = Memo(1)
    diversities: Memo[str | None] = Memo(64)

    def static_url(name: str) -> str:
        return f"/static/{name}?v={content_version(static_files(templates_dir() / name))}"

    def agreement(layout: Layout) -> str | None:
        """The agreement line, computed again only when a generation's files change (it fits models)."""
        return agreements.get("line", fingerprint((), agreement_inputs(layout)), lambda: agreement_line(layout))

    def diversity(layout: Layout, number: int) -> str | None:
        """A generation's diversity line, measured again only when its genomes or pictures change."""
        return diversities.get(number, fingerprint((), diversity_inputs(layout, number)),
                               lambda: diversity_line(layout, number))

    def page(kind: str, view: object) -> HTMLResponse:
        html = environment.get_template(STUDIO_TEMPLATES[kind]).render(
            view=view, token=token, run_name=layout.root.resolve().name, job=breeder.state(),
            measures=measure_names(), static_url=static_url, mark_labels=MARK_LABELS)
        return HTMLResponse(html, headers={"Cache-Control": "no-store"})

    def genome_id_of(text: str) -> str | None:
        """The id named, if it is one of a generation of this run; None otherwise."""
        if not is_genome_id(text):
            return None
        generation, _ = parse_genome_id(text)
        return text if generation in layout.generations() and text in layout.genome_ids(generation) else None

    def picture_of(gid: str | None) -> Path | None:
        return None if gid is None else servable(layout, layout.pictures_by_id(parse_genome_id(gid)[0]).get(gid))

    async def home(request: Request) -> Response:
        """The latest generation's page itself, not a redirect to it: a round trip less for the first
        page (the page's script shows its own address, /generation/N, in the token's)."""
        return await generation_response(layout.latest_generation())

    async def generation(request: Request) -> Response:
        return await generation_response(request.path_params["number"])

    async def generation_response(number: int) -> Response:
        if number not in layout.generations():
            return PlainTextResponse(f"404: no generation {number}\n", 404)
        view = await run_in_threadpool(functools.partial(
            generation_page, layout, number, read=genomes, ready=sheets.ready, frozen=book.frozen,
            diversity=diversity))
        if any(card.cell is None and card.src is not None for card in view.cards):
            sheets.prepare_soon(number)  # the pictures themselves this time; the sheets from the next
        return page("generation", view)

    async def agreement_of(request: Request) -> Response:
        """The agreement line, asked for by the page once it is shown (it fits taste models: never
        on the page's own way)."""
        if request.path_params["number"] not in layout.generations():
            return PlainTextResponse("404: no such generation\n", 404)
        line = await run_in_threadpool(agreement, layout)
        return JSONResponse({"line": line}, headers={"Cache-Control": "no-store"})

    async def genome(request: Request) -> Response:
        gid = genome_id_of(request.path_params["gid"])
        if gid is None:
            return PlainTextResponse("404: no such genome\n", 404)
        return page("genome", await run_in_threadpool(genome_page, layout, gid, genomes))

    async def lineage(request: Request) -> Response:
        gid = genome_id_of(request.path_params["gid"])
        if gid is None:
            return PlainTextResponse("404: no such genome\n", 404)
        down = request.query_params.get("descendants") == "1"
        return page("lineage", await run_in_threadpool(functools.partial(lineage_page, layout, gid, down=down)))

    async def compare(request: Request) -> Response:
        left = genome_id_of(request.query_params.get("a", ""))
        right = genome_id_of(request.query_params.get("b", ""))
        if left is None or right is None:
            return PlainTextResponse("404: compare needs two genomes: ?a=ID&b=ID\n", 404)
        return page("compare", await run_in_threadpool(functools.partial(compare_page, layout, left, right,
                                                                              read=genomes)))

    async def final(request: Request) -> Response:
        gid = genome_id_of(request.path_params["gid"])
        view = None if gid is None else await run_in_threadpool(final_page, layout, gid, genomes)
        if view is None:
            return PlainTextResponse("404: no picture and final export of that genome to compare\n", 404)
        return page("compare", view)

    async def keepers(request: Request) -> Response:
        return page("keepers", await run_in_threadpool(keepers_page, layout))

    async def picture(request: Request) -> Response:
        path = picture_of(genome_id_of(request.path_params["gid"]))
        version = picture_version(path)
        if path is None or version is None:
            return PlainTextResponse("404: no picture of that id\n", 404)
        return file_response(request, path, "image/png", version)

    async def thumbnail(request: Request) -> Response:
        gid = genome_id_of(request.path_params["gid"])
        path = picture_of(gid)
        version = picture_version(path)
        if gid is None or path is None or version is None:
            return PlainTextResponse("404: no picture of that id\n", 404)
        # in memory: answered at once; else read or made in a worker thread
        found, data = thumbnails.kept(gid, version)
        if not found:
            data = await run_in_threadpool(thumbnails.get, gid, path, version)
        if data is None:  # cannot be made (a damaged picture): the picture itself, as it is
            return file_response(request, path, "image/png", version)
        return bytes_response(request, data, "image/jpeg", version, path.stat().st_mtime)

    async def sheet(request: Request) -> Response:
        number, block = request.path_params["number"], request.path_params["block"]
        if number not in layout.generations():
            return PlainTextResponse(f"404: no generation {number}\n", 404)
        cells = await run_in_threadpool(sheets.cells, number, block)
        version = sheet_version(cells)
        if version is None:
            return PlainTextResponse("404: no pictures there\n", 404)
        found, data = sheets.kept(number, block, version)
        if not found:
            data = await run_in_threadpool(sheets.get, number, block, cells, version)
        if data is None:
            return PlainTextResponse("503: the sheet of thumbnails cannot be written (see the studio's log)\n", 503)
        modified = max(p.stat().st_mtime for _, p in cells if p is not None and picture_version(p) is not None)
        return bytes_response(request, data, "image/jpeg", version, modified)

    async def export(request: Request) -> Response:
        from terravolve.export.picture import list_exports, list_flyovers

        name = request.path_params["name"]
        listed = {e.path.name: e.path for e in [*list_exports(layout), *list_flyovers(layout)]}
        found = servable(layout, listed.get(name))
        version = picture_version(found)
        if found is None or version is None:
            return PlainTextResponse("404: no export of that name\n", 404)
        return file_response(request, found, "video/mp4" if name.endswith(MOVIE_SUFFIX) else "image/png", version)

    async def favicon(request: Request) -> Response:
        return Response(FAVICON, media_type="image/svg+xml", headers={"Cache-Control": "private, max-age=86400"})

    async def static(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in STUDIO_STATIC:
            return PlainTextResponse("404\n", 404)
        path = templates_dir() / name
        data = static_files(path)
        return bytes_response(request, data, STUDIO_STATIC[name], content_version(data), path.stat().st_mtime)

    async def rank(request: Request) -> Response:
        number = request.path_params["number"]
        if number not in layout.generations():
            return PlainTextResponse(f"404: no generation {number}\n", 404)
        body = await _json_body(request)
        action = body.get("action")
        gid = genome_id_of(str(body.get("id", "")))
        place = body.get("place")
        try:
            if action == "undo":
                ranking = await run_in_threadpool(book.undo, number)
            elif gid is None or parse_genome_id(gid)[0] != number:
                return JSONResponse({"error": error_lines(f"{body.get('id')!r} is not a genome of "
                                                          f"generation {number}")}, 400)
            elif action == "place" and isinstance(place, int) and not isinstance(place, bool):
                ranking = await run_in_threadpool(book.place, number, gid, place)
            elif action == "remove":
                ranking = await run_in_threadpool(book.remove, number, gid)
            else:
                return JSONResponse({"error": error_lines("unknown ranking action")}, 400)
        except TerravolveError as exc:
            return _error(exc)
        return JSONResponse(_ranking_json(ranking))

    async def keep(request: Request) -> Response:
        from terravolve.rank.favourites import keep as keep_ids
        from terravolve.rank.favourites import unkeep

        body = await _json_body(request)
        gid = genome_id_of(str(body.get("id", "")))
        wanted = body.get("keep")
        if gid is None or not isinstance(wanted, bool):
            return JSONResponse({"error": error_lines(f"keeping needs a genome of this run and keep: "
                                                      f"true or false, not {body!r}")}, 400)
        try:
            _, kept = await run_in_threadpool(keep_ids if wanted else unkeep, layout, [gid])
        except TerravolveError as exc:
            return _error(exc)
        return JSONResponse({"id": gid, "kept": gid in kept, "keepers": kept, "error": []})

    async def breed(request: Request) -> Response:
        body = await _json_body(request)
        try:
            if body.get("kind") == "autopilot":
                generations, measure = body.get("generations"), body.get("measure", "gcf")
                if (not isinstance(generations, int) or isinstance(generations, bool)
                        or not 1 <= generations <= MAX_GENERATION or not isinstance(measure, str)):
                    return JSONResponse({"error": error_lines("autopilot needs a number of generations "
                                                              "and a measure")}, 400)
                if measure not in measure_names():
                    return JSONResponse({"error": error_lines(f"unknown measure {measure!r}")}, 400)
                state = breeder.start_autopilot(generations, measure)
            elif body.get("kind") == "export":
                gid = genome_id_of(str(body.get("id", "")))
                if gid is None:
                    return JSONResponse({"error": error_lines(f"{body.get('id')!r} is not a genome of this run")},
                                        400)
                state = breeder.start_export(gid)
            else:
                state = breeder.start_next()
        except BusyError as exc:
            return _error(exc)
        return JSONResponse(state.to_dict(), 202)

    async def sweep_view(request: Request) -> Response:
        number = request.path_params["number"]
        if number not in layout.generations():
            return PlainTextResponse(f"404: no generation {number}\n", 404)
        return page("sweep", await run_in_threadpool(functools.partial(sweep_page, layout, number, read=genomes)))

    def _number(value: object, low: float, high: float, *, whole: bool = False) -> float | None:
        """A number of the body within [low, high] (a whole one if asked), else None."""
        if isinstance(value, bool) or not isinstance(value, int | float) or (whole and not isinstance(value, int)):
            return None
        return float(value) if low <= value <= high else None

    async def steer(request: Request) -> Response:
        """A lever: children of a genome, a chosen pair's children, a sweep of one gene, or a share
        code's genome; each a generation of its own, rendered and scored in the background."""
        from terravolve.run import steering

        body = await _json_body(request)
        kind = body.get("kind")
        count = _number(body.get("count", 8), 1, steering.MAX_COUNT, whole=True)
        if count is None:
            return JSONResponse({"error": error_lines(f"a count of 1 to {steering.MAX_COUNT}, not "
                                                      f"{body.get('count')!r}")}, 400)
        ids = [genome_id_of(str(body.get(key, ""))) for key in ("id", "a", "b")]
        lever: Any
        try:
            if kind == "children":
                strength = _number(body.get("strength", 0.1), 1e-6, 1.0)
                if ids[0] is None or strength is None:
                    return JSONResponse({"error": error_lines("children need a genome of this run (id) and a "
                                                              "strength in (0, 1]")}, 400)
                gid = ids[0]
                lever = functools.partial(steering.more_like, layout, gid, count=int(count), strength=strength)
                state = breeder.start_steer(lever, lambda made: f"/generation/{made.generation}")
            elif kind == "cross":
                mix = _number(body.get("mix", 0.5), 0.0, 1.0)
                if ids[1] is None or ids[2] is None or mix is None:
                    return JSONResponse({"error": error_lines("a pair needs two genomes of this run (a, b) and "
                                                              "a mix in [0, 1]")}, 400)
                lever = functools.partial(steering.cross_chosen, layout, ids[1], ids[2], count=int(count), mix=mix)
                state = breeder.start_steer(lever, lambda made: f"/generation/{made.generation}")
            elif kind == "sweep":
                steps = _number(body.get("steps", 8), 2, 256, whole=True)
                gene = body.get("gene")
                if ids[0] is None or steps is None or not isinstance(gene, str):
                    return JSONResponse({"error": error_lines("a sweep needs a genome of this run (id), a gene "
                                                              "and 2 to 256 steps")}, 400)
                lever = functools.partial(steering.sweep_gene, layout, ids[0], gene, steps=int(steps))
                state = breeder.start_steer(lever, lambda made: f"/sweep/{made.generation}")
            elif kind == "pick":
                if ids[0] is None:
                    return JSONResponse({"error": error_lines("a pick needs a genome of this run (id)")}, 400)
                lever = functools.partial(steering.pick, layout, ids[0])
                state = breeder.start_steer(lever, lambda made: f"/generation/{made.generation}")
            elif kind == "code":
                code = body.get("code")
                if not isinstance(code, str) or len(code) > 200:
                    return JSONResponse({"error": error_lines("paste a genome code (tv-…)")}, 400)
                from terravolve.model.sharecode import read_share_code

                try:
                    read_share_code(code)  # a mistyped code is told at once, not after a step
                except TerravolveError as exc:
                    return JSONResponse({"error": error_lines(exc)}, 400)
                lever = functools.partial(steering.open_share_code, layout, code)
                state = breeder.start_steer(lever, lambda made: f"/genome/{made.genomes[0].id}")
            else:
                return JSONResponse({"error": error_lines(f"unknown lever {kind!r}")}, 400)
        except BusyError as exc:
            return _error(exc)
        return JSONResponse(state.to_dict(), 202)

    async def locks(request: Request) -> Response:
        from terravolve.run.locks import lock, unlock

        body = await _json_body(request)
        gene, locked = body.get("gene"), body.get("locked")
        if not isinstance(gene, str) or not isinstance(locked, bool):
            return JSONResponse({"error": error_lines("a lock needs a gene and locked: true or false")}, 400)
        try:
            now = await run_in_threadpool(lock if locked else unlock, layout, [gene])
        except TerravolveError as exc:
            return _error(exc)
        return JSONResponse({"locked": list(now), "error": []})

    async def stop(request: Request) -> Response:
        return JSONResponse(breeder.stop().to_dict())

    def rendered_so_far(state: JobState) -> list[dict[str, str]]:
        """The pictures of the generation a running breed makes, as they are in its folder now (each
        as soon as it is there, in whatever order the render stage writes them)."""
        if not state.running or state.kind == EXPORT or state.frozen is None:
            return []
        generation = layout.latest_generation()
        if generation <= state.frozen:  # not bred yet: the generation bred from is being scored
            return []
        try:
            pictures = layout.pictures_by_id(generation)
        except TerravolveError:  # two files naming one id, half-way through a rename: next time
            return []
        found = []
        for gid in sorted(pictures):
            src = picture_url(gid, servable(layout, pictures[gid]))
            if src is not None:
                found.append({"id": gid, "src": src})
        return found

    async def job(request: Request) -> Response:
        state = breeder.state()
        answer = state.to_dict()
        answer["pictures"] = await run_in_threadpool(rendered_so_far, state)
        answer["latest"] = layout.latest_generation()
        return JSONResponse(answer, headers={"Cache-Control": "no-store"})

    routes = [
        Route("/", home),
        Route("/generation/{number:int}", generation),
        Route("/generation/{number:int}/agreement", agreement_of),
        Route("/genome/{gid}", genome),
        Route("/lineage/{gid}", lineage),
        Route("/compare", compare),
        Route("/final/{gid}", final),
        Route("/keepers", keepers),
        Route("/picture/{gid}", picture),
        Route("/thumbnail/{gid}", thumbnail),
        Route("/sheet/{number:int}/{block:int}", sheet),
        Route("/export/{name}", export),
        Route("/static/{name}", static),
        Route("/favicon.ico", favicon),
        Route("/generation/{number:int}/rank", rank, methods=["POST"]),
        Route("/keep", keep, methods=["POST"]),
        Route("/breed", breed, methods=["POST"]),
        Route("/breed/stop", stop, methods=["POST"]),
        Route("/breed/state", job),
        Route("/sweep/{number:int}", sweep_view),
        Route("/steer", steer, methods=["POST"]),
        Route("/locks", locks, methods=["POST"]),
    ]
    # bound to every address (0.0.0.0, ::), it answers to whatever name reaches it
    hosts = None if host in ANY_ADDRESS else LOOPBACK_NAMES | ({host_name(host)} if host else set())
    app = Starlette(routes=routes, middleware=[Middleware(TokenGuard, token=token, hosts=hosts)],
                    exception_handlers={TerravolveError: _run_problem})
    app.state.breeder = breeder
    app.state.layout = layout
    app.state.thumbnails = thumbnails
    app.state.sheets = sheets
    app.state.book = book

    return app
