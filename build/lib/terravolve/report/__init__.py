"""The run report: what happened per generation (history, gather), contact sheets (sheets),
the fitness plot (plot), the gallery page (gallery), all written by build."""
