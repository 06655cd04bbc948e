from __future__ import annotations

from wyfiwyg_cli.commands._common import handles_errors, out_json


@handles_errors
def command():
    """Print the JSON Schema of shot files (point your editor's YAML language server at it)."""
    from wyfiwyg_cli.shotfile.schema import shot_schema

    out_json(shot_schema())
