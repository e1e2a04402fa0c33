"""Compose the configuration from command-line overrides and check it, as one door.

``python -m pipeline`` (before Hydra runs the stage) and ``python -m pipeline why`` both
come through :func:`compose_checked`, so they refuse exactly the same inputs with the
same one line: Hydra's own composition errors (a wrong type, a key the schema does not
know, a group option that does not exist, an override that does not parse) are turned
into an :class:`~madqn.validate.InvalidValue` naming the key, and the composed
configuration then goes through :func:`pipeline.engine.validate.validate` (ranges, and
keys added with ``+`` that the schema does not know).
"""

from __future__ import annotations

import dataclasses
import itertools
import re
from collections.abc import Iterator

from omegaconf import DictConfig, OmegaConf, open_dict

from madqn.validate import InvalidValue
from pipeline.engine.validate import schema_keys, unknown_key, validate

# OmegaConf's conversion messages, said as the rule a value breaks
_CONVERSION = re.compile(r"Value '(?P<value>.*)' of type '\w+' could not be converted to "
                         r"(?P<type>\w+)")
_TYPE_WORDS = {"Integer": "an integer", "Float": "a number", "Boolean": "true or false",
               "String": "a string"}


def _agent_kind(cls: type | None) -> str | None:
    """The controller kind of an agent schema (:func:`pipeline.engine.config.agent_schema`),
    else None."""
    if cls is None or not dataclasses.is_dataclass(cls) or not cls.__name__.endswith(
            "AgentConf"):
        return None
    return next((str(f.default) for f in dataclasses.fields(cls) if f.name == "kind"), None)


def _from_omegaconf(cause: Exception) -> InvalidValue | None:
    """One line for an OmegaConf error raised while merging an override, or None."""
    from omegaconf.errors import ConfigAttributeError, ConfigKeyError, ValidationError

    key = getattr(cause, "full_key", None)
    if not key:
        return None
    text = str(getattr(cause, "msg", None) or cause).splitlines()[0]
    if isinstance(cause, ConfigAttributeError | ConfigKeyError):
        keys = schema_keys(getattr(cause, "object_type", None))
        if not keys:  # a free-form dict (robot.params, effects.params): its keys are added
            where = key.rsplit(".", 1)[0]
            return InvalidValue(key, f"is not set in {where}; add it with +{key}=<value>",
                                show_value=False)
        kind = _agent_kind(getattr(cause, "object_type", None))
        if kind is not None:  # as pipeline.engine.validate._agents says it
            return InvalidValue(key, f"is not a parameter of agent kind {kind!r} (valid: "
                                f"{', '.join(k for k in keys if k != 'kind')})",
                                show_value=False)
        return unknown_key(key, keys)
    if "is not a ListConfig" in text:
        return InvalidValue(key, "must be a list, e.g. [1.0,2.0]", show_value=False)
    match = _CONVERSION.match(text)
    if isinstance(cause, ValidationError) and match:
        rule = f"must be {_TYPE_WORDS.get(match['type'], match['type'])}"
        return InvalidValue(key, f"{rule} (got {match['value']!r})", show_value=False)
    return InvalidValue(key, text[0].lower() + text[1:], show_value=False)


def composition_error(exc: Exception) -> InvalidValue:
    """One line, naming the key, for an error Hydra raised while composing."""
    from hydra.errors import MissingConfigException, OverrideParseException

    if isinstance(exc, MissingConfigException) and exc.missing_cfg_file:
        group, _, option = str(exc.missing_cfg_file).rpartition("/")
        options = [o for o in exc.options or [] if not o.endswith("schema")]
        return InvalidValue(group or "config", f"has no option {option!r} (options: "
                            f"{', '.join(options)})", show_value=False)
    if isinstance(exc, OverrideParseException):
        return InvalidValue(getattr(exc, "override", None) or "overrides",
                            f"does not parse as key=value ({str(exc).splitlines()[0]}; "
                            f"https://hydra.cc/docs/advanced/override_grammar/basic)",
                            show_value=False)
    found = _from_omegaconf(exc.__cause__) if exc.__cause__ is not None else None
    if found is not None:
        return found
    return InvalidValue("overrides", str(exc).splitlines()[0], show_value=False)


def _parsed(overrides: list[str]) -> list:
    """Hydra's parse of each override; one that does not parse is named in the refusal."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import OverrideParseException

    parser = OverridesParser.create()
    out = []
    for line in overrides:
        try:
            out.extend(parser.parse_overrides([line]))
        except OverrideParseException as exc:
            exc.override = line
            raise composition_error(exc) from None
    return out


def compose_checked(overrides: list[str]) -> DictConfig:
    """The configuration ``python -m pipeline <overrides>`` runs, checked (the group choices
    from Hydra's node, which is then dropped, as the run's own config has none); raises
    :class:`InvalidValue` for the first input the run would refuse."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException

    from pipeline.engine.cache import ROOT
    from pipeline.engine.config import register

    _parsed(overrides)
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        try:
            cfg = compose(config_name="config", overrides=list(overrides),
                          return_hydra_config=True)
        except HydraException as exc:
            raise composition_error(exc) from None
    choices = OmegaConf.to_container(cfg.hydra.runtime.choices)
    with open_dict(cfg):
        del cfg["hydra"]  # as the run's own config: the hydra node is Hydra's
    validate(cfg, choices)
    return cfg


def sweep_points(overrides: list[str]) -> Iterator[list[str]]:
    """Single-run override lists that cover every value of every sweep of a multirun
    (each sweep's values in turn, the others at their first), so each value a multirun
    would run is checked once. A sweep that cannot be listed here (``glob``) is skipped."""
    from hydra.errors import HydraException

    choices: list[list[str]] = []
    for o in _parsed(overrides):
        if not o.is_sweep_override():
            choices.append([o.input_line])
            continue
        try:
            values = list(o.sweep_string_iterator())
        except HydraException:
            continue
        choices.append([f"{o.get_key_element()}={val}" for val in values])
    base = [c[0] for c in choices]
    yield base
    for i, c in enumerate(choices):
        for other in itertools.islice(c, 1, None):
            yield [*base[:i], other, *base[i + 1:]]
