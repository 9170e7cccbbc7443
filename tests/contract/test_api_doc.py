"""docs/api.md, the API's prose, against docs/openapi.yaml: every operation
of the document is in it, as `METHOD /path` (a query string may follow),
and it names no operation the document lacks."""
import os
import re

import yaml

SOURCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def read(*parts):
    with open(os.path.join(SOURCE, *parts), encoding="utf-8") as f:
        return f.read()


def operations():
    doc = yaml.safe_load(read("docs", "openapi.yaml"))
    return {"%s %s" % (m.upper(), path) for path, item in doc["paths"].items()
            for m in item if m in ("get", "post", "put", "patch", "delete")}


def test_every_operation_of_the_document_is_in_api_md():
    text = read("docs", "api.md")
    named = set(re.findall(r"`((?:GET|POST|PUT|PATCH|DELETE) /[^`?\s]*)(?:\?[^`]*)?`", text))
    missing = sorted(operations() - named)
    assert not missing, "docs/api.md lacks (as `METHOD /path`, a query allowed): %s" % missing


def test_api_md_names_only_operations_of_the_document():
    named = set(re.findall(r"`((?:GET|POST|PUT|PATCH|DELETE) /[^`?\s]*)(?:\?[^`]*)?`", read("docs", "api.md")))
    unknown = sorted(named - operations())
    assert not unknown, "docs/api.md names operations docs/openapi.yaml does not have: %s" % unknown
