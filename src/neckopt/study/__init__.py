"""Study files: strict YAML loading, validation with line numbers, the JSON Schema."""

from .load import Study, load_study
from .spec import study_spec_model


def json_schema() -> dict:
    """The JSON Schema of study files (for editors: ``# yaml-language-server: $schema=...``)."""
    schema = study_spec_model().model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "neckopt study"
    return schema


__all__ = ["Study", "load_study", "json_schema", "study_spec_model"]
