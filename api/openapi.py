"""The OpenAPI document.

Request bodies are read by hand (``body.py``: size and depth limits before parsing, validation
off the event loop), so FastAPI does not see their models; their schemas are added here as
components, and the routes point at them with ``json_body``.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from pydantic import BaseModel

from caplan.result import Result
from caplan.scenario import Scenario

__all__ = ["install_openapi", "json_body"]


def _component_models() -> list[type[BaseModel]]:
    from .models import IntervalLine, PredictRequest, ResultLine, StreamErrorLine

    return [Scenario, PredictRequest, Result, IntervalLine, ResultLine, StreamErrorLine]


def json_body(schema: str, examples: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """``openapi_extra`` for a route whose JSON body is the component ``schema``."""
    return {
        "requestBody": {
            "required": True,
            "content": {
                "application/json": {
                    "schema": {"$ref": f"#/components/schemas/{schema}"},
                    "examples": examples,
                }
            },
        }
    }


def install_openapi(app: FastAPI, description: str) -> None:
    def build() -> dict[str, Any]:
        if app.openapi_schema:
            return app.openapi_schema
        doc = get_openapi(
            title=app.title, version=app.version, description=description, routes=app.routes
        )
        components = doc.setdefault("components", {}).setdefault("schemas", {})
        for model in _component_models():
            schema = model.model_json_schema(ref_template="#/components/schemas/{model}")
            for name, sub in schema.pop("$defs", {}).items():
                components.setdefault(name, sub)
            components[model.__name__] = schema
        app.openapi_schema = doc
        return doc

    app.openapi = build  # type: ignore[method-assign]
