"""Applications: the command line, the viewer and renderer, named fields, batch runs."""
