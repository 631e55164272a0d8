"""The course's autograder: a pytest plugin that loads an implementation directory and
counts points (plugin.py), property checks with informative failures (checks.py), and
runners that turn a pytest run into scores (run.py)."""
