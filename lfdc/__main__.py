"""``python -m lfdc`` runs the command line."""

from lfdc.cli import main

main()
