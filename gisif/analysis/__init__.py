"""Analysis: the pipeline (``analyze``), its parameters, its result and its files."""
