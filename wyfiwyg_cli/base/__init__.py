"""The common base every layer stands on: the exception hierarchy (`errors`), atomic writes and
bounded reads (`fileio`, `textread`), signals and interrupted work (`interrupt`), local ENU metres
against WGS84 (`geo`), and the package's version. Imports nothing else of the package."""

__version__ = "0.2.0"
