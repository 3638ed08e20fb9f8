"""The jinja2 templates (layout only), installed as the package
``derive.templates`` and read through :mod:`importlib.resources`."""
