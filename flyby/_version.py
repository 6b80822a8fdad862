"""The version of the suite (both packages), written here once; pyproject.toml reads it."""

VERSION = "0.1.0"
