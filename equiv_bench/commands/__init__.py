"""Subcommands of ``equiv-bench``, one module per stage of the pipeline."""
