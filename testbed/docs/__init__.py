"""The docs build: every generated block of README.md and docs/*.md rendered from a committed result file.

:mod:`testbed.docs.blocks` names each block, the file that holds it, its result file and the command that makes
that result; :mod:`testbed.docs.result_files` reads and writes ``docs/results/``; :mod:`testbed.docs.build` is
``python -m testbed.docs``: render every block from the committed results (``--check``: list the stale ones),
or first rerun the studies of the named blocks (``--results NAME ...``).
"""
