"""The machine at work (docs/path.md): a tool path as a dict or a CSV, the elastic error along it, the
commands that cancel it, where to place the path, and mean milling forces."""
