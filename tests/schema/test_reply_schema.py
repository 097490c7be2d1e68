"""api/schema/reply.schema.json and api/COMPARE.md say the same thing of a compare reply:
the reply COMPARE.md shows is a valid reply (its elided stats filled in), and every metric
and tolerance the schema knows is one COMPARE.md defines. Run with the system interpreter
(Debian's python3-jsonschema): /usr/bin/python3 -m pytest tests/schema"""

import json
import pathlib
import re

import jsonschema
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "api" / "schema" / "reply.schema.json").read_text(encoding="utf-8"))
COMPARE_DOC = (ROOT / "api" / "COMPARE.md").read_text(encoding="utf-8")
DEFS = SCHEMA["$defs"]


def doc_reply():
    """The JSON block of COMPARE.md's "The reply" section."""
    section = COMPARE_DOC.split("## The reply", 1)[1]
    block = re.search(r"```json\n(.*?)```", section, re.S)
    return json.loads(block.group(1))


def test_reply_schema_is_valid_draft_2020_12():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


def test_the_documented_compare_reply_is_a_compare_reply():
    reply = doc_reply()
    assert set(reply["stats"]) == {"..."}  # elided in the document
    reply["stats"] = {key: 0 for key in DEFS["stats"]["required"]}
    reply["stats"]["worker_pid"] = 1
    validator = jsonschema.Draft202012Validator(SCHEMA)
    assert list(validator.iter_errors(reply)) == []
    compare_ok = jsonschema.Draft202012Validator({"$defs": DEFS, "$ref": "#/$defs/compare_ok"})
    assert list(compare_ok.iter_errors(reply)) == []


@pytest.mark.parametrize("definition", ["compare_metrics", "compare_tolerance"])
def test_compare_doc_defines_every_field_of(definition):
    for name in DEFS[definition]["properties"]:
        assert f"`{name}`" in COMPARE_DOC, name


def test_compare_blobs_are_named_as_the_doc_says():
    names = DEFS["blob"]["properties"]["name"]["enum"]
    assert names == ["image", "heatmap", "reference"]
    for name in names:
        assert f"(`{name}`)" in COMPARE_DOC, name
