"""Executes a notebook headless (nbclient, the venv's ipykernel) and fails if a cell fails;
the outputs are not written back. Usage: run-notebook.py NOTEBOOK [TIMEOUT_SECS]"""

import sys

import nbclient
import nbformat

path = sys.argv[1]
timeout = int(sys.argv[2]) if len(sys.argv) > 2 else 600
notebook = nbformat.read(path, as_version=4)
# MPLBACKEND=Agg is set by the caller: plots render without a display.
nbclient.NotebookClient(notebook, timeout=timeout, kernel_name="python3").execute()
print(f"{path}: {len(notebook.cells)} cells executed")
