"""Schemathesis hooks for Tessera's contract test (SCHEMATHESIS_HOOKS): a
self-contained .gltf upload (model/gltf+json) is sent as its bytes, as the
other upload types are."""
import schemathesis

schemathesis.serializer.alias("model/gltf+json", "application/octet-stream")
