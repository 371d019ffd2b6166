""" "Did you mean" for a mistyped key: the closest of the keys known at that place.

The known keys come from the pydantic model at the error's location (a scenario
section, one member of a tagged union such as ``reference: {type: sine}``), or from a
stage class's constructor for its parameters.
"""

from __future__ import annotations

import difflib
import inspect
import types
import typing
from collections.abc import Iterable, Sequence
from typing import Any

from pydantic import BaseModel

__all__ = ["did_you_mean", "keys_at", "parameters_of"]


def did_you_mean(word: str, known: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest known key, or ``""`` if none is close."""
    options = sorted({k for k in known if isinstance(k, str)})
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    if not close:  # a case slip (Duration) or a prefix (dur) is still worth a hint
        close = [k for k in options if k.lower() == word.lower() or k.startswith(word)][:1]
    return f"; did you mean {close[0]!r}?" if close else ""


def _models(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation can hold (through Optional, unions, lists,
    dicts and Annotated)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    origin = typing.get_origin(annotation)
    if origin is None:
        return []
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        return _models(args[0])
    if origin in (typing.Union, types.UnionType, list, tuple, dict):
        return [m for a in args for m in _models(a)]
    return []


def _tag(model: type[BaseModel]) -> Any:
    field = model.model_fields.get("type")
    return field.default if field is not None else None


def keys_at(root: type[BaseModel], loc: Sequence[int | str]) -> set[str]:
    """The field names of the model(s) found by following ``loc`` (a pydantic error's
    location, without its last part) from ``root``; empty where it leads nowhere."""
    models = [root]
    for part in loc:
        if isinstance(part, int):
            continue  # a list item: the list's models are already in hand
        tagged = [m for m in models if _tag(m) == part and part not in m.model_fields]
        if tagged:  # a tagged union adds the tag to the location
            models = tagged
            continue
        models = [
            m
            for model in models
            if part in model.model_fields
            for m in _models(model.model_fields[part].annotation)
        ]
        if not models:
            return set()
    return {name for m in models for name in m.model_fields}


def parameters_of(cls: type) -> list[str]:
    """The keyword parameters of ``cls``'s constructor."""
    try:
        params = inspect.signature(cls).parameters.values()
    except (TypeError, ValueError):
        return []
    kinds = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return [p.name for p in params if p.kind in kinds and p.name != "self"]
