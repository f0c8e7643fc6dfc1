"""Study files: strict YAML loading, validation with line numbers, the JSON Schema."""
from .load import Study, load_study, term_name
from .spec import StudySpec


def json_schema() -> dict:
    """The JSON Schema of study files (for editors: ``# yaml-language-server: $schema=...``)."""
    schema = StudySpec.model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "neckopt study"
    return schema


__all__ = ["Study", "StudySpec", "load_study", "json_schema", "term_name"]
