"""The core every stage stands on: the error hierarchy (errors), the run's folder plan and
its file names (paths), atomic writes and guarded reads (atomic), picture files through
OpenImageIO (images), every TSV (tables), the Jinja environment (templates), and a file's
version from its stat (filestat)."""
