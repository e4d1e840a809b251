"""The studio's web application (Starlette): pages, pictures by id, ranking and breeding by POST.

Every request needs the studio's token, from the URL it printed (``?token=``) or the
cookie the first page sets; a state change is a POST that also carries the token
in the ``X-Studio-Token`` header (a cookie alone changes nothing). Pictures are
addressed by genome id and looked up in the run folder; no path from the client
is ever opened.
"""

from __future__ import annotations

import secrets
from collections.abc import Awaitable, Callable
from typing import Any

from jinja2 import Environment, FileSystemLoader, select_autoescape
from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.middleware.base import BaseHTTPMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, HTMLResponse, JSONResponse, PlainTextResponse, RedirectResponse, Response
from starlette.routing import Route

from terravolve.errors import BusyError, TerravolveError, error_lines
from terravolve.measures import measure_names
from terravolve.paths import STUDIO_STATIC, STUDIO_TEMPLATES, Layout, is_genome_id, parse_genome_id, templates_dir
from terravolve.ranking import Ranking
from terravolve.render.settings import RenderSettings
from terravolve.studio.jobs import Breeder
from terravolve.studio.ranks import RankBook
from terravolve.studio.views import compare_page, generation_page, genome_page

COOKIE = "terravolve_studio"
TOKEN_HEADER = "X-Studio-Token"
#: Pictures are addressed with a version of their file (``?v=``), so a browser keeps them.
PICTURE_CACHE = "private, max-age=31536000, immutable"
STATIC_CACHE = "private, max-age=300"
SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self'; object-src 'none'; frame-ancestors 'none'",
    "Referrer-Policy": "no-referrer",
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
}


class TokenMiddleware(BaseHTTPMiddleware):
    """Refuses (403) any request without the token; POSTs need it in a header, not only the cookie."""

    def __init__(self, app: Any, token: str) -> None:
        super().__init__(app)
        self.token = token

    def _allowed(self, request: Request) -> bool:
        if request.method == "POST":
            given = request.headers.get(TOKEN_HEADER, "")
        else:
            given = request.query_params.get("token") or request.cookies.get(COOKIE, "")
        return bool(given) and secrets.compare_digest(given.encode(), self.token.encode())

    async def dispatch(self, request: Request,
                       call_next: Callable[[Request], Awaitable[Response]]) -> Response:
        if not self._allowed(request):
            response: Response = PlainTextResponse(
                "403: this studio needs its token; open the address `terravolve studio` printed\n", 403)
        else:
            response = await call_next(request)
            if request.query_params.get("token"):
                response.set_cookie(COOKIE, self.token, httponly=True, samesite="strict")
        response.headers.update(SECURITY_HEADERS)
        return response


def _error(exc: TerravolveError, status: int = 409) -> JSONResponse:
    return JSONResponse({"error": error_lines(exc)}, status)


def _ranking_json(ranking: Ranking) -> dict[str, object]:
    return {"user": {gid: ranking.entry(gid).rank for gid in ranking.user_ranked},
            "ranks": {e.id: e.rank for e in ranking.entries}, "error": []}


async def _json_body(request: Request) -> dict[str, Any]:
    try:
        body = await request.json()
    except ValueError:
        body = None
    return body if isinstance(body, dict) else {}


def create_app(layout: Layout, token: str, render: RenderSettings = RenderSettings()) -> Starlette:
    """The studio for one run folder, guarded by ``token``; breeds with ``render``'s settings."""
    environment = Environment(loader=FileSystemLoader(templates_dir()), autoescape=select_autoescape(["j2"]),
                              trim_blocks=True, lstrip_blocks=True)
    book = RankBook(layout)
    breeder = Breeder(layout, render)

    def page(kind: str, view: object) -> HTMLResponse:
        html = environment.get_template(STUDIO_TEMPLATES[kind]).render(
            view=view, token=token, run_name=layout.root.resolve().name, job=breeder.state(),
            measures=measure_names())
        return HTMLResponse(html, headers={"Cache-Control": "no-store"})

    def genome_id_of(text: str) -> str | None:
        """The id named, if it is one of a generation of this run; None otherwise."""
        if not is_genome_id(text):
            return None
        generation, _ = parse_genome_id(text)
        return text if generation in layout.generations() and text in layout.genome_ids(generation) else None

    async def home(request: Request) -> Response:
        return RedirectResponse(f"/generation/{layout.latest_generation()}", 303)

    async def generation(request: Request) -> Response:
        number = request.path_params["number"]
        if number not in layout.generations():
            return PlainTextResponse(f"404: no generation {number}\n", 404)
        return page("generation", await run_in_threadpool(generation_page, layout, number))

    async def genome(request: Request) -> Response:
        gid = genome_id_of(request.path_params["gid"])
        if gid is None:
            return PlainTextResponse("404: no such genome\n", 404)
        return page("genome", await run_in_threadpool(genome_page, layout, gid))

    async def compare(request: Request) -> Response:
        left = genome_id_of(request.query_params.get("a", ""))
        right = genome_id_of(request.query_params.get("b", ""))
        if left is None or right is None:
            return PlainTextResponse("404: compare needs two genomes: ?a=ID&b=ID\n", 404)
        return page("compare", await run_in_threadpool(compare_page, layout, left, right))

    async def picture(request: Request) -> Response:
        gid = genome_id_of(request.path_params["gid"])
        path = None if gid is None else layout.pictures_by_id(parse_genome_id(gid)[0]).get(gid)
        if path is None:
            return PlainTextResponse("404: no picture of that id\n", 404)
        cache = PICTURE_CACHE if "v" in request.query_params else "private, no-cache"
        return FileResponse(path, media_type="image/png", headers={"Cache-Control": cache})

    async def static(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in STUDIO_STATIC:
            return PlainTextResponse("404\n", 404)
        return FileResponse(templates_dir() / name, media_type=STUDIO_STATIC[name],
                            headers={"Cache-Control": STATIC_CACHE})

    async def rank(request: Request) -> Response:
        number = request.path_params["number"]
        if number not in layout.generations():
            return PlainTextResponse(f"404: no generation {number}\n", 404)
        body = await _json_body(request)
        action = body.get("action")
        gid = genome_id_of(str(body.get("id", "")))
        try:
            if action == "undo":
                ranking = await run_in_threadpool(book.undo, number)
            elif gid is None or parse_genome_id(gid)[0] != number:
                return JSONResponse({"error": error_lines(f"{body.get('id')!r} is not a genome of "
                                                          f"generation {number}")}, 400)
            elif action == "place" and isinstance(body.get("place"), int):
                ranking = await run_in_threadpool(book.place, number, gid, body["place"])
            elif action == "remove":
                ranking = await run_in_threadpool(book.remove, number, gid)
            else:
                return JSONResponse({"error": error_lines("unknown ranking action")}, 400)
        except TerravolveError as exc:
            return _error(exc)
        return JSONResponse(_ranking_json(ranking))

    async def breed(request: Request) -> Response:
        body = await _json_body(request)
        try:
            if body.get("kind") == "autopilot":
                generations, measure = body.get("generations"), body.get("measure", "gcf")
                if not isinstance(generations, int) or generations < 1 or not isinstance(measure, str):
                    return JSONResponse({"error": error_lines("autopilot needs a number of generations "
                                                              "and a measure")}, 400)
                from terravolve.measures import measure_names

                if measure not in measure_names():
                    return JSONResponse({"error": error_lines(f"unknown measure {measure!r}")}, 400)
                state = breeder.start_autopilot(generations, measure)
            else:
                state = breeder.start_next()
        except BusyError as exc:
            return _error(exc)
        return JSONResponse(state.to_dict(), 202)

    async def stop(request: Request) -> Response:
        return JSONResponse(breeder.stop().to_dict())

    async def job(request: Request) -> Response:
        return JSONResponse(breeder.state().to_dict(), headers={"Cache-Control": "no-store"})

    routes = [
        Route("/", home),
        Route("/generation/{number:int}", generation),
        Route("/genome/{gid}", genome),
        Route("/compare", compare),
        Route("/picture/{gid}", picture),
        Route("/static/{name}", static),
        Route("/generation/{number:int}/rank", rank, methods=["POST"]),
        Route("/breed", breed, methods=["POST"]),
        Route("/breed/stop", stop, methods=["POST"]),
        Route("/breed/state", job),
    ]
    app = Starlette(routes=routes, middleware=[Middleware(TokenMiddleware, token=token)])
    app.state.breeder = breeder
    app.state.layout = layout
    return app
