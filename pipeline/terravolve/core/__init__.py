"""The core every stage stands on: the error hierarchy (errors), the run's folder plan and
its file names (paths), atomic writes and guarded reads (atomic), and picture files through
OpenImageIO (images)."""
