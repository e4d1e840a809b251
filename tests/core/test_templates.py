"""Tests of terravolve.core.templates: the one factory of Jinja2 environments, strict everywhere."""

from __future__ import annotations

import jinja2
import pytest

from terravolve.core.templates import template_environment


@pytest.mark.parametrize("html", [True, False])
def test_every_environment_refuses_a_name_its_caller_did_not_give(html: bool) -> None:
    environment = template_environment(html=html)
    assert environment.undefined is jinja2.StrictUndefined
    with pytest.raises(jinja2.UndefinedError):
        environment.from_string("{{ missing }}").render()


def test_pages_are_escaped_and_trimmed_scenes_are_text_as_written() -> None:
    page = template_environment(html=True).from_string("{% if true %}\n  <b>{{ x }}</b>\n{% endif %}\n")
    assert page.render(x="<&>") == "  <b>&lt;&amp;&gt;</b>\n"
    scene = template_environment(html=False).from_string("{% if true %}\n#declare A = {{ x }};\n{% endif %}\n")
    assert scene.render(x="<1>") == "\n#declare A = <1>;\n\n"


def test_one_environment_per_kind_and_the_studio_drops_the_last_newline() -> None:
    assert template_environment(html=True) is template_environment(html=True)
    studio = template_environment(html=True, keep_trailing_newline=False)
    assert studio is not template_environment(html=True)
    assert studio.from_string("<p>{{ x }}</p>\n").render(x=1) == "<p>1</p>"
    assert template_environment(html=True).from_string("<p>{{ x }}</p>\n").render(x=1) == "<p>1</p>\n"
