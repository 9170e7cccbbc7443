"""The `tessera` command-line client: one module per job (HTTP, content ids,
job fields, event stream, progress display, commands)."""
